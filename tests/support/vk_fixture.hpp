// Test support: one Vulkan context per test binary with the Khronos validation layer on. The test main
// fails any test during which the layer printed a message.
#pragma once
#include <memory>
#include <vector>

#include "ratbody/backend.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::test {

// The shared validated context (created on first use; RATBODY_DEVICE picks the device).
std::shared_ptr<gpu::Context> context();
bool context_created();
// Backends over that context; fresh per call, so a test can drop pending work.
std::unique_ptr<Backend> vk_backend();
std::unique_ptr<Backend> ref_backend();
// Both, vk first: for checks that must hold on each backend.
std::vector<std::unique_ptr<Backend>> both_backends();

}  // namespace ratbody::test
