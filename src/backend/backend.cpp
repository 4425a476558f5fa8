#include <cstring>
#include <stdexcept>

#include "backend/checks.hpp"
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

Tensor Backend::tensor_u32(std::span<const uint32_t> words) {
  std::vector<float> bits(words.size());
  std::memcpy(bits.data(), words.data(), words.size_bytes());
  return tensor(bits);
}

std::vector<uint32_t> Backend::read_u32(const Tensor& t) {
  const std::vector<float> bits = read(t);
  std::vector<uint32_t> words(bits.size());
  std::memcpy(words.data(), bits.data(), bits.size() * sizeof(float));
  return words;
}

std::vector<float> Backend::read(const Tensor& t) {
  std::vector<float> v(t.size());
  read(t, v);
  return v;
}

// ---- argument checks, shared by every backend ----------------------------------------------------

void Backend::write(Tensor& t, std::span<const float> v) {
  check_owned(t, "write");
  if (v.size() != t.size()) throw std::invalid_argument("write: " + std::to_string(v.size()) + " values for a tensor of " + std::to_string(t.size()));
  run_write(t, v);
}

void Backend::read(const Tensor& t, std::span<float> v) {
  check_owned(t, "read");
  if (v.size() != t.size()) throw std::invalid_argument("read: room for " + std::to_string(v.size()) + " values, tensor of " + std::to_string(t.size()));
  run_read(t, v);
}

void Backend::fill(Tensor& t, float value) {
  check_owned(t, "fill");
  run_fill(t, value);
}

void Backend::copy(const Tensor& src, Tensor& dst) {
  check_owned(src, "copy");
  check_owned(dst, "copy");
  if (src.size() != dst.size()) throw std::invalid_argument("copy: size mismatch");
  run_copy(src, dst);
}

void Backend::gemm(const GemmOp& op, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias) {
  check_owned(a, "gemm A");
  check_owned(b, "gemm B");
  check_owned(c, "gemm C");
  if (bias) check_owned(*bias, "gemm bias");
  const GemmOp r = op.resolved();
  detail::check_gemm(r, a, b, c, bias);
  run_gemm(r, a, b, c, bias);
}

void Backend::elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha) {
  check_owned(a, "elementwise a");
  check_owned(y, "elementwise y");
  if (b) check_owned(*b, "elementwise b");
  detail::check_elementwise(op, a, b, y);
  run_elementwise(op, a, b, y, alpha);
}

void Backend::reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) {
  check_owned(x, "reduce_sum x");
  check_owned(y, "reduce_sum y");
  detail::check_reduce(axis, rows, cols, x, y);
  run_reduce_sum(axis, rows, cols, x, y);
}

void Backend::layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta, Tensor& y,
                        Tensor& mean, Tensor& rstd) {
  for (const Tensor* t : {&x, &gamma, &beta, (const Tensor*)&y, (const Tensor*)&mean, (const Tensor*)&rstd})
    check_owned(*t, "layernorm");
  detail::check_layernorm(op, x, gamma, beta, y, mean, rstd);
  run_layernorm(op, x, gamma, beta, y, mean, rstd);
}

void Backend::layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& mean,
                                 const Tensor& rstd, const Tensor& dy, Tensor& dx, Tensor& dgamma, Tensor& dbeta) {
  for (const Tensor* t : {&x, &gamma, &mean, &rstd, &dy, (const Tensor*)&dx, (const Tensor*)&dgamma, (const Tensor*)&dbeta})
    check_owned(*t, "layernorm_backward");
  detail::check_layernorm(op, x, gamma, gamma, dy, mean, rstd);
  detail::need(dx, uint64_t(op.rows) * op.cols, "layernorm_backward", "dx");
  detail::need(dgamma, op.cols, "layernorm_backward", "dgamma");
  detail::need(dbeta, op.cols, "layernorm_backward", "dbeta");
  run_layernorm_backward(op, x, gamma, mean, rstd, dy, dx, dgamma, dbeta);
}

void Backend::softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y) {
  check_owned(x, "softmax");
  check_owned(y, "softmax");
  if (keep) check_owned(*keep, "softmax");
  detail::check_softmax(op, x, keep, y);
  run_softmax(op, x, keep, y);
}

void Backend::softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx) {
  check_owned(y, "softmax_backward");
  check_owned(dy, "softmax_backward");
  check_owned(dx, "softmax_backward");
  detail::check_softmax(op, y, nullptr, dy);
  detail::need(dx, uint64_t(op.rows) * op.cols, "softmax_backward", "dx");
  run_softmax_backward(op, y, dy, dx);
}

void Backend::adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v) {
  for (const Tensor* t : {(const Tensor*)&param, &grad, (const Tensor*)&m, (const Tensor*)&v}) check_owned(*t, "adamw");
  detail::check_adamw(op, param, grad, m, v);
  run_adamw(op, param, grad, m, v);
}

void Backend::point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask, Tensor& dist,
                       Tensor& grad) {
  for (const Tensor* t : {&pred, &target, &mask, (const Tensor*)&dist, (const Tensor*)&grad}) check_owned(*t, "point_l2");
  detail::check_point_l2(op, pred, target, mask, dist, grad);
  run_point_l2(op, pred, target, mask, dist, grad);
}

void Backend::position_consistency(const PositionConsistencyOp& op, const PositionConsistencyTensors& tables,
                                   const Tensor& x, Tensor& dist, Tensor& grad) {
  for (const Tensor* t : {&tables.neighbours, &tables.coef, &tables.user_offset, &tables.users, &x, (const Tensor*)&dist,
                          (const Tensor*)&grad})
    check_owned(*t, "position_consistency");
  detail::check_position_consistency(op, tables, x, dist, grad);
  if (op.frames == 0 || op.n == 0) return;
  run_position_consistency(op, tables, x, dist, grad);
}

void Backend::silhouette_loss(const SilhouetteLossOp& op, const Tensor& cameras, const Tensor& dt, const Tensor& x,
                              Tensor& loss, Tensor& grad) {
  for (const Tensor* t : {&cameras, &dt, &x, (const Tensor*)&loss, (const Tensor*)&grad}) check_owned(*t, "silhouette_loss");
  detail::check_silhouette_loss(op, cameras, dt, x, loss, grad);
  if (op.frames == 0) return;
  run_silhouette_loss(op, cameras, dt, x, loss, grad);
}

void Backend::positional_encoding(const PositionalEncodingOp& op, const Tensor& coords, Tensor& dst) {
  for (const Tensor* t : {&coords, (const Tensor*)&dst}) check_owned(*t, "positional_encoding");
  detail::check_positional_encoding(op, coords, dst);
  if (op.rows == 0 || op.features() == 0) return;
  run_positional_encoding(op, coords, dst);
}

void Backend::arap_local(const ArapOp& op, const ArapRingTensors& ring, const Tensor& U, Tensor& R) {
  for (const Tensor* t : {&ring.offset, &ring.local, &U, (const Tensor*)&R}) check_owned(*t, "arap_local");
  detail::check_arap("arap_local", op, ring.offset, ring.local, U, 3, R, 6);
  if (R.offset() % 4 != 0) throw std::invalid_argument("arap_local: R must start at a multiple of 4 floats");
  if (op.n == 0 || op.frames == 0) return;
  run_arap_local(op, ring, U, R);
}

void Backend::arap_rhs(const ArapOp& op, const ArapRingTensors& ring, const Tensor& R, Tensor& rhs) {
  for (const Tensor* t : {&ring.offset, &ring.rhs, &R, (const Tensor*)&rhs}) check_owned(*t, "arap_rhs");
  detail::check_arap("arap_rhs", op, ring.offset, ring.rhs, R, 6, rhs, 3);
  if (R.offset() % 4 != 0) throw std::invalid_argument("arap_rhs: R must start at a multiple of 4 floats");
  if (op.n == 0 || op.frames == 0) return;
  run_arap_rhs(op, ring, R, rhs);
}

void Backend::arap_subst(const ArapSubstOp& op, const Tensor& rows, const Tensor& entries, const Tensor& b, Tensor& x) {
  for (const Tensor* t : {&rows, &entries, &b, (const Tensor*)&x}) check_owned(*t, "arap_subst");
  detail::check_arap_subst(op, rows, entries, b, x);
  if (op.blocks == 0 || op.k == 0) return;
  run_arap_subst(op, rows, entries, b, x);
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
