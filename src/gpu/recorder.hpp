// Records kernel dispatches and copies into one command buffer, with a memory barrier between
// consecutive commands (every command may read what the previous wrote), then submits and waits.
// It keeps every buffer it references alive until the work is done, so callers may drop tensors freely.
#pragma once
#include <vulkan/vulkan.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/pipeline.hpp"

namespace ratbody::gpu {

class Recorder {
 public:
  explicit Recorder(detail::Device& d);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // One dispatch. `bindings[i]` is bound to binding i; push constants are copied now.
  void dispatch(const Pipeline& p, std::span<const std::shared_ptr<Buffer>> bindings, const void* push,
                size_t push_bytes, uint32_t gx, uint32_t gy = 1, uint32_t gz = 1);
  void copy(const std::shared_ptr<Buffer>& src, size_t src_offset, const std::shared_ptr<Buffer>& dst,
            size_t dst_offset, size_t bytes);
  void fill(const std::shared_ptr<Buffer>& dst, size_t offset, size_t bytes, uint32_t word);

  // Submit what was recorded and wait for it; then the recorder is empty again.
  void submit_and_wait();
  bool empty() const { return commands_ == 0; }

 private:
  void begin_if_needed();
  void barrier();
  void hold(const std::shared_ptr<Buffer>& b) { alive_.push_back(b); }

  static constexpr uint32_t kMaxSets = 1024;  // dispatches per submission before an automatic flush
  detail::Device& d_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  std::shared_ptr<Buffer> dummy_;  // bound to the bindings a kernel does not use
  bool recording_ = false;
  uint32_t commands_ = 0, sets_ = 0;
  std::vector<std::string> labels_;  // kernel of each timed dispatch, in order
  std::vector<std::shared_ptr<Buffer>> alive_;
};

}  // namespace ratbody::gpu
