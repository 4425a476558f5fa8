// The --backend / --device options of the commands that run the model, and the one parser of backend names.
#pragma once
#include <memory>
#include <string>

#include "cli/args.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::cli {

// `default_backend` is vk everywhere but `experiment` (ref: its many trainings run fastest on the CPU path), whose
// `why_default` says so in --help.
inline void add_backend_options(Args& a, const std::string& default_backend = "vk", const std::string& why_default = "") {
  a.option("backend", default_backend, "vk (the Vulkan kernels, on the GPU) or ref (the CPU references)" + why_default)
      .option("device", "", "Vulkan device, by index or name substring (see `ratbody devices`; with --backend vk)");
}

// "vk" or "ref" as --backend gives it; BadInput naming the command, the option and the value otherwise.
inline std::string backend_name(const Args& a) {
  const std::string& name = a.str("backend");
  if (name != "vk" && name != "ref") throw BadInput(a.command() + ": " + a.spelled("backend") + " must be vk or ref, got '" + name + "'");
  return name;
}

inline std::unique_ptr<Backend> backend_from(const Args& a) {
  if (backend_name(a) == "ref") return make_ref_backend();
  gpu::ContextOptions co;
  co.device = a.str("device");
  return make_vk_backend(std::make_shared<gpu::Context>(co));
}

}  // namespace ratbody::cli
