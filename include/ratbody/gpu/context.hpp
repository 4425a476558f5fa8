// The Vulkan compute context: one instance, one chosen physical device, one compute queue.
// Headless (no window system). Vulkan types stay out of this header: a program that links ratbody needs
// no Vulkan headers.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ratbody::gpu {

namespace detail {
struct Device;
}

struct DeviceInfo {
  uint32_t index = 0;           // position in vkEnumeratePhysicalDevices
  std::string name;             // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string type;             // discrete | integrated | virtual | cpu | other
  std::string driver;           // driver name and info, e.g. "llvmpipe Mesa 22.3.6"
  std::string api_version;      // e.g. "1.3.230"
  uint32_t subgroup_size = 0;
  bool subgroup_shuffle = false;  // subgroupShuffle available in compute shaders
  uint32_t shared_memory_bytes = 0;          // maxComputeSharedMemorySize
  std::array<uint32_t, 3> max_workgroup_size{};
  uint32_t max_workgroup_invocations = 0;
  std::array<uint32_t, 3> max_workgroup_count{};
  uint32_t max_push_constant_bytes = 0;
  uint64_t max_storage_buffer_range = 0;
  uint64_t max_memory_allocation_bytes = 0;  // maxMemoryAllocationSize: the largest single allocation
  bool timestamps = false;
  bool chosen = false;
};

struct ContextOptions {
  // Index ("1") or case-insensitive name substring ("llvmpipe", "nvidia"). Empty: $RATBODY_DEVICE, and if
  // that is unset the best device by type (discrete > integrated > virtual > cpu). A request that matches
  // no device throws InputError (it is the caller's input); no device at all throws GpuError.
  std::string device;
  // Enable VK_LAYER_KHRONOS_validation with a debug messenger that records every message.
  // Also enabled by RATBODY_VALIDATION=1. Throws GpuError when the layer is not installed.
  bool validation = false;
  // Per-kernel GPU times from timestamp queries, printed at exit. Also enabled by RATBODY_PROFILE=1.
  bool profile = false;
};

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& device() const;

  // Every Vulkan device visible to the loader, with the one `options` would choose flagged.
  static std::vector<DeviceInfo> list_devices(const ContextOptions& options = {});

  // Validation-layer messages seen so far (warnings and errors; empty when validation is off).
  std::vector<std::string> validation_messages() const;
  void clear_validation_messages();

  // The per-kernel timing table so far (empty string when profiling is off).
  std::string profile_report() const;
  bool profiling() const;

  detail::Device& impl() { return *d_; }

 private:
  std::unique_ptr<detail::Device> d_;
};

}  // namespace ratbody::gpu
