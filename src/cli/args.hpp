// A small strict option parser for the subcommands: every option is declared with its default and help,
// `--help` lists them, an unknown option or a missing value is a BadInput error naming the option.
#pragma once
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace ratbody::cli {

// Thrown for wrong arguments; main() prints it and exits with kExitBadInput.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  Args(std::string command, std::string summary) : command_(std::move(command)), summary_(std::move(summary)) {}

  // Declare options before parse(). A flag takes no value; an option's default "" means "not given".
  Args& option(const std::string& name, const std::string& default_value, const std::string& help);
  Args& flag(const std::string& name, const std::string& help);

  // Returns false when --help was asked (the help text has been printed).
  bool parse(const std::vector<std::string>& args);

  const std::string& str(const std::string& name) const;
  bool given(const std::string& name) const;
  bool on(const std::string& flag) const;
  long integer(const std::string& name) const;  // BadInput when not an integer
  double number(const std::string& name) const;
  std::string required(const std::string& name) const;  // BadInput when empty
  std::string help() const;

 private:
  struct Spec {
    std::string default_value, help;
    bool is_flag = false;
  };
  std::string command_, summary_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> given_;
};

}  // namespace ratbody::cli
