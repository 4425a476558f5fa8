// A GPU allocation over the device's limits (issue 22 item 4) is a GpuError that names the size asked for and the
// limit, made before Vulkan is called (past a limit Vulkan's behaviour is undefined: a validation error, a crash or
// a driver's own failure), and the device goes on working. On lavapipe: maxStorageBufferRange 128 MiB (a tensor one
// kernel can address), maxMemoryAllocationSize and the one memory heap 2 GiB. Under the validation layer (the test
// main fails a test during which it printed anything).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/device.hpp"
#include "ratbody/error.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {

// Bytes this process holds on all the device's memory heaps.
uint64_t held(gpu::detail::Device& d) {
  uint64_t sum = 0;
  for (const auto& h : d.heap_bytes_held) sum += h.load();
  return sum;
}

std::string gpu_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const GpuError& e) {
    return e.what();
  }
  return "";
}

TEST(ReliabilityGpuLimits, the_device_reports_its_allocation_limits) {
  const gpu::DeviceInfo& info = test::context()->device();
  EXPECT_GT(info.max_storage_buffer_range, 0u);
  EXPECT_GT(info.max_memory_allocation_bytes, 0u);
}

TEST(ReliabilityGpuLimits, a_tensor_past_max_storage_buffer_range_is_an_error_naming_both_sizes) {
  auto be = test::vk_backend();
  const uint64_t limit = test::context()->device().max_storage_buffer_range;
  const size_t floats = size_t(limit / 4) + 1024;  // 4 kB past the limit
  const uint64_t bytes = uint64_t(floats) * 4 + 16;
  const std::string msg = gpu_error_of([&] { (void)be->tensor(floats); });
  std::printf("%s\n", msg.c_str());  // what a user reads
  ASSERT_FALSE(msg.empty()) << "a tensor of " << bytes << " bytes was allocated past the limit of " << limit;
  EXPECT_NE(msg.find("maxStorageBufferRange"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(" + std::to_string(bytes) + " bytes)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(" + std::to_string(limit) + " bytes)"), std::string::npos) << msg;
  EXPECT_NE(msg.find(test::context()->device().name), std::string::npos) << msg;
  // The device is still usable: a tensor within the limit is written and read back.
  Tensor t = be->tensor(std::vector<float>{1, 2, 3});
  EXPECT_EQ(be->read(t), (std::vector<float>{1, 2, 3}));
  EXPECT_TRUE(test::context()->validation_messages().empty());
}

TEST(ReliabilityGpuLimits, a_tensor_of_more_bytes_than_size_t_holds_is_an_error) {
  auto be = test::vk_backend();
  const std::string msg = gpu_error_of([&] { (void)be->tensor(SIZE_MAX / 2); });
  EXPECT_NE(msg.find("more bytes than size_t holds"), std::string::npos) << msg;
}

// A staging buffer (no storage-buffer range applies) past maxMemoryAllocationSize: refused before vkCreateBuffer.
TEST(ReliabilityGpuLimits, a_buffer_past_max_memory_allocation_size_is_an_error_naming_both_sizes) {
  auto ctx = test::context();
  const uint64_t limit = ctx->device().max_memory_allocation_bytes;
  const std::string msg = gpu_error_of([&] { gpu::Buffer b(ctx->impl(), size_t(limit) + 4096, true); });
  std::printf("%s\n", msg.c_str());
  ASSERT_FALSE(msg.empty());
  EXPECT_NE(msg.find("maxMemoryAllocationSize"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(" + std::to_string(limit + 4096) + " bytes)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(" + std::to_string(limit) + " bytes)"), std::string::npos) << msg;
  // What a buffer holds is counted on its heap while it lives, and given back.
  const uint64_t before = held(ctx->impl());
  {
    gpu::Buffer b(ctx->impl(), 1 << 20, true);
    EXPECT_GE(held(ctx->impl()), before + (1u << 20));
  }
  EXPECT_EQ(held(ctx->impl()), before);
  EXPECT_TRUE(ctx->validation_messages().empty());
}

}  // namespace
}  // namespace ratbody
