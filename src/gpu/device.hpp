// Internal: what a Context owns. Everything Vulkan lives here and in the other src/gpu files.
#pragma once
#include <vulkan/vulkan.h>

#include <array>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "gpu/profiler.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::gpu {

class Pipeline;

// One descriptor scheme for every kernel: set 0 holds kMaxBindings storage buffers, and one push-constant
// range of kPushConstantBytes covers every kernel's parameters. Kernels bind what they use.
inline constexpr uint32_t kMaxBindings = 8;
inline constexpr uint32_t kPushConstantBytes = 128;

namespace detail {

struct Device {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMemoryProperties memory{};
  DeviceInfo info;
  float timestamp_period_ns = 1.0f;
  bool validation = false;

  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
  VkCommandPool command_pool = VK_NULL_HANDLE;

  // Pipelines built from embedded SPIR-V, keyed by kernel name and specialization constants.
  std::mutex pipelines_mutex;
  std::map<std::string, std::unique_ptr<Pipeline>> pipelines;

  mutable std::mutex messages_mutex;
  std::vector<std::string> messages;

  Profiler profiler;

  // Bytes of device memory this process holds on each heap (Buffer), for an allocation error that says why.
  std::array<std::atomic<uint64_t>, VK_MAX_MEMORY_HEAPS> heap_bytes_held{};

  ~Device();
};

}  // namespace detail
}  // namespace ratbody::gpu
