// `ratbody devices`: every Vulkan device with its limits, and which one is chosen.
#include <cstdio>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/devices.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::cli {

void print_devices(const std::string& request) {
  gpu::ContextOptions o;
  o.device = request;
  auto devices = gpu::Context::list_devices(o);
  std::printf("Vulkan devices (%zu):\n", devices.size());
  for (const auto& d : devices) {
    std::printf("%s [%u] %s\n", d.chosen ? "*" : " ", d.index, d.name.c_str());
    std::printf("      type %s, driver %s, Vulkan %s\n", d.type.c_str(), d.driver.c_str(), d.api_version.c_str());
    std::printf("      subgroup size %u, shared memory %u bytes, max workgroup %ux%ux%u (%u invocations)\n",
                d.subgroup_size, d.shared_memory_bytes, d.max_workgroup_size[0], d.max_workgroup_size[1],
                d.max_workgroup_size[2], d.max_workgroup_invocations);
    std::printf("      max workgroups %ux%ux%u, push constants %u bytes, storage buffer range %llu bytes, timestamps %s\n",
                d.max_workgroup_count[0], d.max_workgroup_count[1], d.max_workgroup_count[2],
                d.max_push_constant_bytes, static_cast<unsigned long long>(d.max_storage_buffer_range),
                d.timestamps ? "yes" : "no");
  }
  for (const auto& d : devices)
    if (d.chosen) std::printf("chosen: [%u] %s (--device or RATBODY_DEVICE pick another by index or name)\n", d.index, d.name.c_str());
}

namespace {
int run(const std::vector<std::string>& argv) {
  Args args("devices", "List every Vulkan device, its limits, and the one ratbody would use.");
  args.option("device", "", "index or name substring of the device to choose (default: $RATBODY_DEVICE, else the best)");
  if (!args.parse(argv)) return kExitOk;
  print_devices(args.str("device"));
  return kExitOk;
}
CommandRegistration reg("devices", {"list Vulkan devices and the one that is chosen", run});
}  // namespace

}  // namespace ratbody::cli
