// Vulkan results become GpuError exceptions with the call and the result's name.
#pragma once
#include <vulkan/vulkan.h>

#include <string>

#include "ratbody/error.hpp"

namespace ratbody::gpu {

const char* result_name(VkResult r);

inline void check(VkResult r, const char* call) {
  if (r == VK_SUCCESS) return;
  std::string msg = std::string(call) + " failed: " + result_name(r);
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY) msg += " (out of memory)";
  if (r == VK_ERROR_DEVICE_LOST) msg += " (the device was lost: a kernel may have run too long or faulted)";
  throw GpuError(msg);
}

}  // namespace ratbody::gpu

#define RB_VK(call) ::ratbody::gpu::check((call), #call)
