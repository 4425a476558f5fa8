// ratbody: the command-line tool. Subcommands live in src/cli/cmd_*.cpp and register themselves.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/version.hpp"
#include "ratbody/error.hpp"

namespace ratbody::cli {
std::map<std::string, Command>& commands() {
  static std::map<std::string, Command> table;
  return table;
}
}  // namespace ratbody::cli

static void usage() {
  std::printf("usage: ratbody COMMAND [options]   (ratbody COMMAND --help for its options; ratbody --version)\n\ncommands:\n");
  for (const auto& [name, cmd] : ratbody::cli::commands()) std::printf("  %-12s %s\n", name.c_str(), cmd.summary.c_str());
}

int main(int argc, char** argv) {
  using namespace ratbody::cli;
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    usage();
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  if (std::string(argv[1]) == "--version") {
    std::printf("%s\n", version_line().c_str());
    return kExitOk;
  }
  auto it = commands().find(argv[1]);
  if (it == commands().end()) {
    std::fprintf(stderr, "ratbody: unknown command '%s'\n", argv[1]);
    usage();
    return kExitBadInput;
  }
  try {
    return it->second.run(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const BadInput& e) {
    std::fprintf(stderr, "ratbody %s: %s\n", argv[1], e.what());
    return kExitBadInput;
  } catch (const ratbody::InputError& e) {
    std::fprintf(stderr, "ratbody %s: %s\n", argv[1], e.what());
    return kExitBadInput;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the file system refuses (too long, not a folder, no space, ...): the user's to fix, so bad input,
    // naming the path rather than the library call that met it.
    std::string paths = e.path1().string();
    if (!e.path2().empty()) paths += " -> " + e.path2().string();
    std::fprintf(stderr, "ratbody %s: %s: %s\n", argv[1], paths.empty() ? "a path" : paths.c_str(), e.code().message().c_str());
    return kExitBadInput;
  } catch (const ratbody::GpuError& e) {
    // The GPU runtime failed or a limit of the device was met (a tensor too large for it): said as it is, not as a
    // fault of ratbody's; exit 1, as the input itself may be fine on a larger device.
    std::fprintf(stderr, "ratbody %s: %s\n", argv[1], e.what());
    return kExitInternal;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ratbody %s: internal error: %s\n", argv[1], e.what());
    return kExitInternal;
  }
}
