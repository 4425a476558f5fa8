// `ratbody demo`: the main job of `make demo`. For now: the device list and the kernel self-check.
// (The full pipeline — simulate, train, predict, evaluate — joins it as those parts land.)
#include <cstdio>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/devices.hpp"

namespace ratbody::cli {
namespace {
int run(const std::vector<std::string>& argv) {
  Args args("demo", "The main job on built-in data: list devices, self-check the kernels.");
  args.option("device", "", "index or name substring of the device (default: $RATBODY_DEVICE, else the best)");
  args.option("seed", "1", "seed of the random inputs");
  if (!args.parse(argv)) return kExitOk;
  print_devices(args.str("device"));
  std::printf("\n");
  return print_selfcheck(args.str("device"), static_cast<uint64_t>(args.integer("seed"))) ? kExitInternal : kExitOk;
}
CommandRegistration reg("demo", {"the main job of `make demo`", run});
}  // namespace
}  // namespace ratbody::cli
