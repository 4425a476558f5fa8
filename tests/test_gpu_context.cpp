// The Vulkan runtime: device listing and choice, the validation messenger, errors, profiling.
#include <gtest/gtest.h>
#include <vulkan/vulkan.h>

#include <cstdlib>
#include <cstring>
#include <set>

#include "gpu/device.hpp"
#include "gpu/pipeline.hpp"
#include "ratbody/error.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

TEST(gpu_context, lists_devices_and_flags_exactly_one_chosen) {
  auto devices = gpu::Context::list_devices();
  ASSERT_FALSE(devices.empty());
  int chosen = 0;
  for (const auto& d : devices) {
    chosen += d.chosen;
    EXPECT_FALSE(d.name.empty());
    EXPECT_GT(d.subgroup_size, 0u);
    EXPECT_GE(d.max_workgroup_invocations, 64u);
  }
  EXPECT_EQ(chosen, 1);
}

TEST(gpu_context, picks_by_index_and_by_name) {
  auto devices = gpu::Context::list_devices();
  gpu::ContextOptions by_index;
  by_index.validation = true;
  by_index.device = std::to_string(devices.back().index);
  EXPECT_EQ(gpu::Context(by_index).device().name, devices.back().name);
  gpu::ContextOptions by_name;
  by_name.validation = true;
  by_name.device = devices.front().name.substr(0, 4);
  EXPECT_NE(gpu::Context(by_name).device().name.find(by_name.device), std::string::npos);
}

TEST(gpu_context, unknown_device_is_a_clear_error) {
  gpu::ContextOptions o;
  o.device = "no-such-device-xyz";
  try {
    gpu::Context c(o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no Vulkan device matches 'no-such-device-xyz'"), std::string::npos) << e.what();
  }
  o.device = "99";
  EXPECT_THROW(gpu::Context{o}, InputError);
}

TEST(gpu_context, lavapipe_is_visible_to_the_loader) {
  // The CPU device is the one every machine has (mesa-vulkan-drivers).
  bool found = false;
  for (const auto& d : gpu::Context::list_devices()) found |= d.name.find("llvmpipe") != std::string::npos;
  EXPECT_TRUE(found);
}

TEST(gpu_context, validation_messenger_records_a_bad_call) {
  // A deliberately invalid call (a zero-sized buffer) must reach the messenger: proof that a clean run
  // of the other tests means something.
  auto ctx = ratbody::test::context();
  auto& d = ctx->impl();
  ASSERT_TRUE(d.validation);
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = 0;
  ci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer b = VK_NULL_HANDLE;
  vkCreateBuffer(d.device, &ci, nullptr, &b);
  if (b) vkDestroyBuffer(d.device, b, nullptr);
  auto messages = ctx->validation_messages();
  EXPECT_FALSE(messages.empty());
  bool mentions = false;
  for (auto& m : messages) mentions |= m.find("size") != std::string::npos;
  EXPECT_TRUE(mentions);
  ctx->clear_validation_messages();  // expected messages: do not fail this test in the listener
}

TEST(gpu_context, profiling_reports_per_kernel_times) {
  gpu::ContextOptions o;
  o.profile = true;
  o.validation = true;
  auto ctx = std::make_shared<gpu::Context>(o);
  if (!ctx->device().timestamps) GTEST_SKIP() << "device has no compute timestamps";
  auto be = make_vk_backend(ctx);
  Tensor a = be->tensor(random_vector(64 * 64, 1)), c = be->tensor(64 * 64);
  be->gemm({.M = 64, .N = 64, .K = 64}, a, a, c);
  be->elementwise(EwOp::relu, c, nullptr, c);
  be->finish();
  std::string report = ctx->profile_report();
  EXPECT_NE(report.find("gemm"), std::string::npos) << report;
  EXPECT_NE(report.find("elementwise"), std::string::npos) << report;
  EXPECT_TRUE(ctx->validation_messages().empty());
}

TEST(gpu_context, unknown_kernel_is_a_clear_error) {
  auto ctx = ratbody::test::context();
  try {
    gpu::spirv("no_such_kernel");
    FAIL();
  } catch (const GpuError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_kernel"), std::string::npos);
  }
}

TEST(gpu_context, selfcheck_passes) {
  auto rows = selfcheck(ratbody::test::context(), 3);
  ASSERT_GE(rows.size(), 24u);
  std::set<std::string> kernels;
  for (auto& r : rows) kernels.insert(r.kernel);
  // Every embedded kernel is in the self-check.
  for (const char* k : {"gemm", "elementwise", "reduce_rows", "reduce_cols", "layernorm", "layernorm_bwd", "softmax", "softmax_bwd", "adamw", "point_l2"})
    EXPECT_TRUE(kernels.count(k)) << k;
  for (auto& r : rows) EXPECT_TRUE(r.pass) << r.kernel << " " << r.shape << " error " << r.error;
}

TEST(gpu_context, every_kernel_is_bitwise_reproducible) {
  // Each self-check case three times on fresh backends (ctest runs this with LP_NUM_THREADS=2).
  for (auto& c : standard_cases(5)) ratbody::test::expect_bitwise_reproducible(c.kc, c.kernel + " " + c.shape);
}
