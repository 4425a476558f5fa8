#include "support/vk_fixture.hpp"

namespace ratbody::test {
namespace {
std::shared_ptr<gpu::Context>& slot() {
  static std::shared_ptr<gpu::Context> ctx;
  return ctx;
}
}  // namespace

std::shared_ptr<gpu::Context> context() {
  if (!slot()) {
    gpu::ContextOptions o;
    o.validation = true;
    slot() = std::make_shared<gpu::Context>(o);
  }
  return slot();
}

bool context_created() { return slot() != nullptr; }
std::unique_ptr<Backend> vk_backend() { return make_vk_backend(context()); }
std::unique_ptr<Backend> ref_backend() { return make_ref_backend(); }
std::vector<std::unique_ptr<Backend>> both_backends() {
  std::vector<std::unique_ptr<Backend>> v;
  v.push_back(vk_backend());
  v.push_back(ref_backend());
  return v;
}

}  // namespace ratbody::test
