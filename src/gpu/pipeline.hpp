// A compute pipeline built from an embedded SPIR-V kernel and its specialization constants
// (constant_id 0..n-1, each one 32-bit word). Pipelines are cached per device by name and constants.
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>

#include "gpu/device.hpp"

namespace ratbody::gpu {

class Pipeline {
 public:
  Pipeline(detail::Device& d, const std::string& kernel, std::span<const uint32_t> spec);
  ~Pipeline();
  VkPipeline handle() const { return pipeline_; }
  const std::string& kernel() const { return kernel_; }

 private:
  detail::Device& d_;
  std::string kernel_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
};

// The cached pipeline for (kernel, spec); built on first use. Throws GpuError for an unknown kernel.
Pipeline& pipeline(detail::Device& d, const std::string& kernel, std::span<const uint32_t> spec);

// The embedded SPIR-V of a kernel (shaders/NAME.comp); throws for an unknown name.
std::span<const uint32_t> spirv(const std::string& kernel);

// Specialization constants as words: floats by their bits.
inline uint32_t spec_word(float f) {
  uint32_t w;
  static_assert(sizeof w == sizeof f);
  __builtin_memcpy(&w, &f, sizeof w);
  return w;
}

}  // namespace ratbody::gpu
