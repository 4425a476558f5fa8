// A small strict option parser for the subcommands: every option is declared with its default and help,
// `--help` lists them, an unknown option or a missing value is a BadInput error naming the option. Typed
// readers (integer_in, number_in, yes) check a value and name the option, the value and what was expected.
#pragma once
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace ratbody::cli {

// Thrown for wrong arguments; main() prints it and exits with kExitBadInput.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Whether number_in's ends belong to the range: [lo, hi], (lo, hi], [lo, hi).
enum class Ends { closed, open_low, open_high };

class Args {
 public:
  Args(std::string command, std::string summary) : command_(std::move(command)), summary_(std::move(summary)) {}

  // Declare options before parse(). A flag takes no value; an option's default "" means "not given".
  Args& option(const std::string& name, const std::string& default_value, const std::string& help);
  // An option without which the command cannot run: marked "(required)" in --help, and parse() fails without it.
  Args& required_option(const std::string& name, const std::string& help);
  Args& flag(const std::string& name, const std::string& help);
  // A yes/no option: `--name` or `--name=yes` turns it on, `--no-name` off; `--name 1` / `--name 0` (and
  // true/false, yes/no, on/off) are read too, the spelling of the 0/1 options it replaces.
  Args& boolean(const std::string& name, bool default_value, const std::string& help);
  // `old_name` is read as `name` (a renamed option, kept for one release); --help lists it with `name`.
  Args& alias(const std::string& old_name, const std::string& name);

  // Returns false when --help was asked (the help text has been printed).
  bool parse(const std::vector<std::string>& args);

  const std::string& str(const std::string& name) const;
  bool given(const std::string& name) const;
  bool on(const std::string& flag_or_boolean) const;
  long integer(const std::string& name) const;  // BadInput when not an integer
  double number(const std::string& name) const;
  // BadInput naming the option, the value and the range when the value is not an integer / finite number in it.
  long integer_in(const std::string& name, long lo, long hi) const;
  double number_in(const std::string& name, double lo, double hi = std::numeric_limits<double>::infinity(),
                   Ends ends = Ends::closed) const;
  std::string required(const std::string& name) const;  // BadInput when empty
  // "--name" as the user wrote it (an old name when given by it), for messages about its value.
  std::string spelled(const std::string& name) const;
  const std::string& command() const { return command_; }
  std::string help() const;

 private:
  enum class Kind { option, flag, boolean };
  struct Spec {
    std::string default_value, help;
    Kind kind = Kind::option;
    bool required = false;
    std::vector<std::string> old_names;
  };
  Args& declare(const std::string& name, Spec spec);
  std::string command_, summary_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::string> aliases_;  // old name -> name
  std::map<std::string, std::string> values_, spelled_;
  std::map<std::string, bool> given_;
};

}  // namespace ratbody::cli
