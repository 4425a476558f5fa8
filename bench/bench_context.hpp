// One Vulkan context per benchmark process (device from RATBODY_DEVICE, else the best).
#pragma once
#include <memory>
#include <string>

#include "ratbody/backend.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::bench {

inline std::shared_ptr<gpu::Context> context() {
  static auto ctx = std::make_shared<gpu::Context>();
  return ctx;
}

inline std::unique_ptr<Backend> backend(const std::string& name) {
  return make_backend(name, name == "vk" ? context() : nullptr);
}

}  // namespace ratbody::bench
