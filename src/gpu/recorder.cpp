#include "gpu/recorder.hpp"

#include "gpu/vk_check.hpp"

namespace ratbody::gpu {

Recorder::Recorder(detail::Device& d) : d_(d) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = d.command_pool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  RB_VK(vkAllocateCommandBuffers(d.device, &ai, &cmd_));

  VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kMaxSets * kMaxBindings};
  VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pi.maxSets = kMaxSets;
  pi.poolSizeCount = 1;
  pi.pPoolSizes = &size;
  RB_VK(vkCreateDescriptorPool(d.device, &pi, nullptr, &pool_));

  if (d.profiler.enabled) {
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = 2 * kMaxSets;
    RB_VK(vkCreateQueryPool(d.device, &qi, nullptr, &queries_));
  }
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  RB_VK(vkCreateFence(d.device, &fi, nullptr, &fence_));
  dummy_ = std::make_shared<Buffer>(d, 16);
}

Recorder::~Recorder() {
  try {
    if (!empty()) submit_and_wait();
  } catch (...) {
    // A destructor must not throw; the error was already reported by whoever waited last.
  }
  vkDestroyFence(d_.device, fence_, nullptr);
  if (queries_) vkDestroyQueryPool(d_.device, queries_, nullptr);
  vkDestroyDescriptorPool(d_.device, pool_, nullptr);
  vkFreeCommandBuffers(d_.device, d_.command_pool, 1, &cmd_);
}

void Recorder::begin_if_needed() {
  if (recording_) return;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  RB_VK(vkBeginCommandBuffer(cmd_, &bi));
  if (queries_) vkCmdResetQueryPool(cmd_, queries_, 0, 2 * kMaxSets);
  recording_ = true;
}

// Every command may depend on every earlier one: make all shader and transfer writes visible to all
// shader and transfer accesses. Conservative, and cheap next to a dispatch.
void Recorder::barrier() {
  if (commands_ == 0) return;
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT;
  VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  vkCmdPipelineBarrier(cmd_, stages, stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

void Recorder::dispatch(const Pipeline& p, std::span<const std::shared_ptr<Buffer>> bindings, const void* push,
                        size_t push_bytes, uint32_t gx, uint32_t gy, uint32_t gz) {
  if (bindings.size() > kMaxBindings) throw GpuError(p.kernel() + ": more than 8 bindings");
  if (push_bytes > kPushConstantBytes) throw GpuError(p.kernel() + ": push constants exceed 128 bytes");
  const auto& maxc = d_.info.max_workgroup_count;
  if (gx == 0 || gy == 0 || gz == 0) return;  // nothing to do
  if (gx > maxc[0] || gy > maxc[1] || gz > maxc[2])
    throw GpuError(p.kernel() + ": dispatch of " + std::to_string(gx) + "x" + std::to_string(gy) + "x" +
                   std::to_string(gz) + " workgroups exceeds the device's limit");
  if (sets_ == kMaxSets) submit_and_wait();
  begin_if_needed();

  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool_;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &d_.set_layout;
  VkDescriptorSet set;
  RB_VK(vkAllocateDescriptorSets(d_.device, &ai, &set));
  VkDescriptorBufferInfo infos[kMaxBindings];
  VkWriteDescriptorSet writes[kMaxBindings];
  for (uint32_t i = 0; i < kMaxBindings; ++i) {
    const auto& b = i < bindings.size() && bindings[i] ? bindings[i] : dummy_;
    hold(b);
    infos[i] = {b->handle(), 0, VK_WHOLE_SIZE};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(d_.device, kMaxBindings, writes, 0, nullptr);

  barrier();
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, p.handle());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, d_.pipeline_layout, 0, 1, &set, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cmd_, d_.pipeline_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
  if (queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 2 * sets_);
  vkCmdDispatch(cmd_, gx, gy, gz);
  if (queries_) {
    vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 2 * sets_ + 1);
    labels_.push_back(p.kernel());
  }
  ++sets_;
  ++commands_;
}

void Recorder::copy(const std::shared_ptr<Buffer>& src, size_t src_offset, const std::shared_ptr<Buffer>& dst,
                    size_t dst_offset, size_t bytes) {
  if (bytes == 0) return;
  begin_if_needed();
  barrier();
  hold(src);
  hold(dst);
  VkBufferCopy region{src_offset, dst_offset, bytes};
  vkCmdCopyBuffer(cmd_, src->handle(), dst->handle(), 1, &region);
  ++commands_;
}

void Recorder::fill(const std::shared_ptr<Buffer>& dst, size_t offset, size_t bytes, uint32_t word) {
  if (bytes == 0) return;
  begin_if_needed();
  barrier();
  hold(dst);
  vkCmdFillBuffer(cmd_, dst->handle(), offset, bytes, word);
  ++commands_;
}

void Recorder::submit_and_wait() {
  if (!recording_) return;
  // Make the results visible to host reads of mapped memory.
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  RB_VK(vkEndCommandBuffer(cmd_));
  recording_ = false;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  RB_VK(vkQueueSubmit(d_.queue, 1, &si, fence_));
  RB_VK(vkWaitForFences(d_.device, 1, &fence_, VK_TRUE, UINT64_MAX));
  RB_VK(vkResetFences(d_.device, 1, &fence_));
  if (queries_ && !labels_.empty()) {
    std::vector<uint64_t> ts(2 * labels_.size());
    RB_VK(vkGetQueryPoolResults(d_.device, queries_, 0, static_cast<uint32_t>(ts.size()), ts.size() * 8, ts.data(), 8,
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    for (size_t i = 0; i < labels_.size(); ++i)
      d_.profiler.add(labels_[i], static_cast<double>(ts[2 * i + 1] - ts[2 * i]) * d_.timestamp_period_ns);
  }
  labels_.clear();
  RB_VK(vkResetCommandBuffer(cmd_, 0));
  RB_VK(vkResetDescriptorPool(d_.device, pool_, 0));
  alive_.clear();
  commands_ = sets_ = 0;
}

}  // namespace ratbody::gpu
