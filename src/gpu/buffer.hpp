// A device buffer. Mapped directly where the device has host-visible, host-coherent, device-local memory
// (lavapipe, integrated GPUs); otherwise device-local and reached through staging copies.
#pragma once
#include <vulkan/vulkan.h>

#include <cstddef>

#include "gpu/device.hpp"

namespace ratbody::gpu {

class Buffer {
 public:
  Buffer(detail::Device& d, size_t bytes, bool host_only = false);  // host_only: a staging buffer
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  size_t bytes() const { return bytes_; }
  void* mapped() const { return mapped_; }  // nullptr where not host-visible
  bool host_visible() const { return mapped_ != nullptr; }

 private:
  detail::Device& d_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  size_t bytes_ = 0;
  uint32_t heap_ = 0;        // the memory heap allocated from
  uint64_t allocated_ = 0;   // bytes allocated there (the memory requirement, at least bytes_)
};

}  // namespace ratbody::gpu
