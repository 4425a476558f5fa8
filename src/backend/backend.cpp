#include <stdexcept>

#include "ratbody/backend.hpp"
#include "ratbody/error.hpp"

namespace ratbody {

Tensor Tensor::slice(size_t offset, size_t count) const {
  if (offset + count > size_)
    throw std::out_of_range("Tensor::slice(" + std::to_string(offset) + ", " + std::to_string(count) +
                            ") of a tensor of " + std::to_string(size_));
  Tensor t = *this;
  t.offset_ = offset_ + offset;
  t.size_ = count;
  return t;
}

Tensor Backend::tensor(size_t n) {
  Tensor t;
  t.storage_ = allocate(n);
  t.storage_->size = n;
  t.backend_ = this;
  t.size_ = n;
  return t;
}

Tensor Backend::tensor(std::span<const float> values) {
  Tensor t = tensor(values.size());
  write(t, values);
  return t;
}

std::vector<float> Backend::read(const Tensor& t) {
  std::vector<float> v(t.size());
  read(t, v);
  return v;
}

void Backend::check_owned(const Tensor& t, const char* what) const {
  if (!t) throw std::invalid_argument(std::string(what) + ": empty tensor handle");
  if (t.backend() != this)
    throw std::invalid_argument(std::string(what) + ": tensor belongs to another backend (" +
                                (t.backend() ? t.backend()->name() : "none") + ", not " + name() + ")");
}

std::unique_ptr<Backend> make_backend(const std::string& name, std::shared_ptr<gpu::Context> context) {
  if (name == "ref") return make_ref_backend();
  if (name == "vk") return make_vk_backend(std::move(context));
  throw InputError("unknown backend '" + name + "' (expected vk or ref)");
}

}  // namespace ratbody
