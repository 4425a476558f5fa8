// The `ratbody` command's subcommands. Each src/cli/cmd_*.cpp registers one with a static
// CommandRegistration, so adding a subcommand touches no other file.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace ratbody::cli {

// Exit codes: 0 success, 2 bad input (arguments or files), 1 internal failure.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;

struct Command {
  std::string summary;  // one line for `ratbody --help`
  std::function<int(const std::vector<std::string>& args)> run;  // args exclude the subcommand name
};

std::map<std::string, Command>& commands();

struct CommandRegistration {
  CommandRegistration(const std::string& name, Command command) { commands().emplace(name, std::move(command)); }
};

}  // namespace ratbody::cli
