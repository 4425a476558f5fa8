// The --backend / --device options of the commands that run the model.
#pragma once
#include <memory>
#include <string>

#include "cli/args.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::cli {

inline void add_backend_options(Args& a) {
  a.option("backend", "vk", "vk (Vulkan kernels) or ref (CPU references)")
      .option("device", "", "Vulkan device, by index or name substring (see `ratbody devices`)");
}

inline std::unique_ptr<Backend> backend_from(const Args& a, const std::string& command) {
  const std::string name = a.str("backend");
  if (name == "ref") return make_ref_backend();
  if (name != "vk") throw BadInput(command + ": --backend must be vk or ref, got '" + name + "'");
  gpu::ContextOptions co;
  co.device = a.str("device");
  return make_vk_backend(std::make_shared<gpu::Context>(co));
}

}  // namespace ratbody::cli
