// Argument checks shared by the backends: the op's shape against the tensors' sizes.
#pragma once
#include <stdexcept>
#include <string>

#include "ratbody/backend.hpp"

namespace ratbody::detail {

inline void need(const Tensor& t, uint64_t n, const char* op, const char* what) {
  if (t.size() < n)
    throw std::invalid_argument(std::string(op) + ": " + what + " holds " + std::to_string(t.size()) +
                                " elements, needs " + std::to_string(n));
}

inline void check_gemm(const GemmOp& r, const Tensor& a, const Tensor& b, const Tensor& c, const Tensor* bias) {
  need(a, r.extent_a(), "gemm", "A");
  need(b, r.extent_b(), "gemm", "B");
  need(c, r.extent_c(), "gemm", "C");
  if (bias) need(*bias, r.N, "gemm", "bias");
}

inline void check_elementwise(EwOp op, const Tensor& a, const Tensor* b, const Tensor& y) {
  std::string name = "elementwise " + to_string(op);
  if (a.size() != y.size()) throw std::invalid_argument(name + ": a and y differ in size");
  if (is_binary(op) && (!b || b->size() != y.size()))
    throw std::invalid_argument(name + ": needs b of the same size as y");
}

inline void check_reduce(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, const Tensor& y) {
  need(x, uint64_t(rows) * cols, "reduce_sum", "x");
  need(y, axis == ReduceAxis::rows ? cols : rows, "reduce_sum", "y");
}

}  // namespace ratbody::detail

namespace ratbody::detail {

// Row kernels loop over the columns a few times per invocation (shaders/limits.glsl).
inline constexpr uint32_t kMaxRowCols = 8192;

inline void check_rows(const char* op, uint32_t rows, uint32_t cols) {
  if (cols == 0 || rows == 0) throw std::invalid_argument(std::string(op) + ": rows and cols must be positive");
  if (cols > kMaxRowCols)
    throw std::invalid_argument(std::string(op) + ": at most " + std::to_string(kMaxRowCols) + " columns, got " +
                                std::to_string(cols));
}

inline void check_layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta,
                            const Tensor& y, const Tensor& mean, const Tensor& rstd) {
  check_rows("layernorm", op.rows, op.cols);
  const uint64_t n = uint64_t(op.rows) * op.cols;
  need(x, n, "layernorm", "x");
  need(y, n, "layernorm", "y");
  need(gamma, op.cols, "layernorm", "gamma");
  need(beta, op.cols, "layernorm", "beta");
  need(mean, op.rows, "layernorm", "mean");
  need(rstd, op.rows, "layernorm", "rstd");
}

inline void check_softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, const Tensor& y) {
  check_rows("softmax", op.rows, op.cols);
  need(x, uint64_t(op.rows) * op.cols, "softmax", "x");
  need(y, uint64_t(op.rows) * op.cols, "softmax", "y");
  if (keep) {
    if (op.rows_per_mask == 0 || op.rows % op.rows_per_mask != 0)
      throw std::invalid_argument("softmax: rows_per_mask must divide rows");
    need(*keep, uint64_t(op.rows / op.rows_per_mask) * op.cols, "softmax", "keep");
  }
}

inline void check_adamw(const AdamWOp& op, const Tensor& p, const Tensor& g, const Tensor& m, const Tensor& v) {
  if (op.step == 0) throw std::invalid_argument("adamw: step counts from 1");
  if (g.size() != p.size() || m.size() != p.size() || v.size() != p.size())
    throw std::invalid_argument("adamw: param, grad, m and v must have the same size");
}

}  // namespace ratbody::detail

namespace ratbody::detail {
inline void check_point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask,
                           const Tensor& dist, const Tensor& grad) {
  need(pred, uint64_t(3) * op.n, "point_l2", "pred");
  need(target, uint64_t(3) * op.n, "point_l2", "target");
  need(mask, op.n, "point_l2", "mask");
  need(dist, op.n, "point_l2", "dist");
  need(grad, uint64_t(3) * op.n, "point_l2", "grad");
}
}  // namespace ratbody::detail

namespace ratbody::detail {
inline void check_arap(const char* name, const ArapOp& op, const Tensor& offset, const Tensor& table, const Tensor& in,
                       uint64_t in_per, const Tensor& out, uint64_t out_per) {
  need(offset, uint64_t(op.n) + 1, name, "ring offset");
  if (table.size() % 4 != 0 || table.offset() % 4 != 0)
    throw std::invalid_argument(std::string(name) + ": the ring table holds 4 words per entry from a multiple of 4");
  need(in, in_per * op.n * op.frames, name, "input");
  need(out, out_per * op.n * op.frames, name, "output");
}

inline void check_position_consistency(const PositionConsistencyOp& op, const PositionConsistencyTensors& t,
                                       const Tensor& x, const Tensor& dist, const Tensor& grad) {
  const char* k = "position_consistency";
  need(t.neighbours, uint64_t(3) * op.n, k, "neighbours");
  need(t.coef, uint64_t(4) * op.n, k, "coef");
  need(t.user_offset, uint64_t(op.n) + 1, k, "user_offset");
  need(t.users, uint64_t(4) * op.n, k, "users");  // each point's own term and three neighbour roles
  need(x, uint64_t(3) * op.n * op.frames, k, "x");
  need(dist, uint64_t(op.n) * op.frames, k, "dist");
  need(grad, uint64_t(3) * op.n * op.frames, k, "grad");
  if (t.coef.offset() % 4 != 0) throw std::invalid_argument("position_consistency: coef must start at a multiple of 4 floats");
}

inline void check_arap_subst(const ArapSubstOp& op, const Tensor& rows, const Tensor& entries, const Tensor& b,
                             const Tensor& x) {
  need(rows, uint64_t(24) * op.blocks, "arap_subst", "blocks");
  need(b, uint64_t(op.b_rows) * op.k, "arap_subst", "b");
  need(x, uint64_t(op.x_rows) * op.k, "arap_subst", "x");
  if (entries.size() % 8 != 0) throw std::invalid_argument("arap_subst: entries must hold 8 words per entry");
  if (rows.offset() % 4 != 0 || entries.offset() % 4 != 0)
    throw std::invalid_argument("arap_subst: blocks and entries must start at a multiple of 4 words");
  if (b.storage() == x.storage() && b.offset() < x.offset() + x.size() && x.offset() < b.offset() + b.size())
    throw std::invalid_argument("arap_subst: x overlaps b");
}
}  // namespace ratbody::detail

namespace ratbody::detail {
// Limits of the silhouette kernels: the per-frame pass loops over a frame's points 64 at a time (once, then over their 3 n gradients) and the
// per-point pass over its views (limits.glsl).
inline constexpr uint32_t kSilhouetteMaxPoints = 1u << 19, kSilhouetteMaxViews = 1024;

inline void check_silhouette_loss(const SilhouetteLossOp& op, const Tensor& cameras, const Tensor& dt, const Tensor& x,
                                  const Tensor& loss, const Tensor& grad) {
  const char* k = "silhouette_loss";
  if (op.frames > 0 && (op.n == 0 || op.views == 0))
    throw std::invalid_argument("silhouette_loss: n and views must be positive");
  if (op.n > kSilhouetteMaxPoints)
    throw std::invalid_argument("silhouette_loss: at most " + std::to_string(kSilhouetteMaxPoints) + " points per frame, got " +
                                std::to_string(op.n));
  if (op.views > kSilhouetteMaxViews)
    throw std::invalid_argument("silhouette_loss: at most " + std::to_string(kSilhouetteMaxViews) + " views per frame, got " +
                                std::to_string(op.views));
  need(cameras, uint64_t(kSilhouetteCameraFloats) * op.frames * op.views, k, "cameras");
  if (cameras.offset() % 4 != 0) throw std::invalid_argument("silhouette_loss: cameras must start at a multiple of 4 floats");
  need(dt, op.frames ? 4 : 0, k, "dt");  // at least one 2 x 2 image
  need(x, uint64_t(3) * op.n * op.frames, k, "x");
  need(loss, uint64_t(2) * op.frames, k, "loss");
  need(grad, uint64_t(3) * op.n * op.frames, k, "grad");
  if (uint64_t(op.frames) * op.n * 3 > 0xffffffffull) throw std::invalid_argument("silhouette_loss: x exceeds 32-bit indexing");
}

inline void check_positional_encoding(const PositionalEncodingOp& op, const Tensor& coords, const Tensor& dst) {
  const char* k = "positional_encoding";
  if (op.rows > 0 && (op.tokens == 0 || op.coords == 0 || op.frequencies == 0))
    throw std::invalid_argument("positional_encoding: tokens, coords and frequencies must be positive");
  if (op.frequencies > 24) throw std::invalid_argument("positional_encoding: at most 24 frequencies (2^l stays exact)");
  if (uint64_t(op.column) + op.features() > op.stride)
    throw std::invalid_argument("positional_encoding: column " + std::to_string(op.column) + " + " +
                                std::to_string(op.features()) + " features exceed the stride " + std::to_string(op.stride));
  need(coords, uint64_t(op.tokens) * op.coords, k, "coords");
  if (op.rows > 0) need(dst, uint64_t(op.rows - 1) * op.stride + op.column + op.features(), k, "dst");
  if (uint64_t(op.rows) * op.stride > 0xffffffffull) throw std::invalid_argument("positional_encoding: dst exceeds 32-bit indexing");
}
}  // namespace ratbody::detail
