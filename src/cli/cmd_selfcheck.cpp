// `ratbody selfcheck`: every kernel on the chosen Vulkan device against its CPU reference.
#include <chrono>
#include <cstdio>
#include <memory>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/devices.hpp"
#include "ratbody/check.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::cli {

int print_selfcheck(const std::string& device, uint64_t seed) {
  gpu::ContextOptions o;
  o.device = device;
  auto ctx = std::make_shared<gpu::Context>(o);
  auto t0 = std::chrono::steady_clock::now();
  auto rows = selfcheck(ctx, seed);
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("kernel self-check on %s (seed %llu): vk against ref, normalised error sum(a-b)^2/sum(b^2)\n",
              ctx->device().name.c_str(), static_cast<unsigned long long>(seed));
  std::printf("  %-14s %-24s %12s %10s  %s\n", "kernel", "shape", "error", "tolerance", "result");
  int failed = 0;
  for (const auto& r : rows) {
    std::printf("  %-14s %-24s %12.3e %10.0e  %s\n", r.kernel.c_str(), r.shape.c_str(), r.error, r.tolerance,
                r.pass ? "pass" : "FAIL");
    failed += !r.pass;
  }
  std::printf("self-check: %zu passed, %d failed (%.2f s)\n", rows.size() - failed, failed, secs);
  return failed;
}

namespace {
int run(const std::vector<std::string>& argv) {
  Args args("selfcheck", "Run every kernel on the Vulkan device and compare it with its CPU reference.");
  args.option("device", "", "index or name substring of the device (default: $RATBODY_DEVICE, else the best)");
  args.option("seed", "1", "seed of the random inputs");
  if (!args.parse(argv)) return kExitOk;
  const auto seed = static_cast<uint64_t>(args.integer_in("seed", 0, 1L << 40));
  return print_selfcheck(args.str("device"), seed) ? kExitInternal : kExitOk;
}
CommandRegistration reg("selfcheck", {"check every GPU kernel against its CPU reference", run});
}  // namespace

}  // namespace ratbody::cli
