#include "gpu/pipeline.hpp"

#include <map>
#include <vector>

#include "gpu/vk_check.hpp"

namespace ratbody::gpu {
namespace embedded {
const std::map<std::string, std::span<const uint32_t>>& shader_table();
}

std::span<const uint32_t> spirv(const std::string& kernel) {
  const auto& table = embedded::shader_table();
  auto it = table.find(kernel);
  if (it == table.end()) throw GpuError("no embedded kernel named '" + kernel + "'");
  return it->second;
}

Pipeline::Pipeline(detail::Device& d, const std::string& kernel, std::span<const uint32_t> spec)
    : d_(d), kernel_(kernel) {
  auto code = spirv(kernel);
  VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  mi.codeSize = code.size() * sizeof(uint32_t);
  mi.pCode = code.data();
  RB_VK(vkCreateShaderModule(d.device, &mi, nullptr, &module_));

  std::vector<VkSpecializationMapEntry> entries(spec.size());
  for (uint32_t i = 0; i < spec.size(); ++i) entries[i] = {i, i * 4u, 4};
  VkSpecializationInfo si{static_cast<uint32_t>(entries.size()), entries.data(), spec.size() * 4, spec.data()};

  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module_;
  ci.stage.pName = "main";
  ci.stage.pSpecializationInfo = spec.empty() ? nullptr : &si;
  ci.layout = d.pipeline_layout;
  VkResult r = vkCreateComputePipelines(d.device, VK_NULL_HANDLE, 1, &ci, nullptr, &pipeline_);
  if (r != VK_SUCCESS) {
    vkDestroyShaderModule(d.device, module_, nullptr);
    check(r, ("vkCreateComputePipelines(" + kernel + ")").c_str());
  }
}

Pipeline::~Pipeline() {
  if (pipeline_) vkDestroyPipeline(d_.device, pipeline_, nullptr);
  if (module_) vkDestroyShaderModule(d_.device, module_, nullptr);
}

Pipeline& pipeline(detail::Device& d, const std::string& kernel, std::span<const uint32_t> spec) {
  std::string key = kernel;
  for (uint32_t w : spec) key += ":" + std::to_string(w);
  std::lock_guard lock(d.pipelines_mutex);
  auto& slot = d.pipelines[key];
  if (!slot) slot = std::make_unique<Pipeline>(d, kernel, spec);
  return *slot;
}

}  // namespace ratbody::gpu
