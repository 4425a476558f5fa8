// Two backends, one interface. Numerical code is written once against Backend; the caller picks `vk`
// (the GLSL kernels) or `ref` (the plain CPU references in kernels_ref/), never a kernel.
//
//   auto be = ratbody::make_backend("vk");           // or "ref"
//   Tensor a = be->tensor(host_a), b = be->tensor(host_b), c = be->tensor(m * n);
//   be->gemm({.M = m, .N = n, .K = k}, a, b, c);
//   be->read(c, host_c);                             // waits for the work
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "ratbody/ops.hpp"

namespace ratbody {

namespace gpu {
class Context;
}

class Backend;

namespace detail {
struct Storage {
  virtual ~Storage() = default;
  size_t size = 0;  // float32 elements
};
}  // namespace detail

// A float32 array owned by a backend, or a contiguous view (slice) of one. Cheap to copy (shared).
class Tensor {
 public:
  Tensor() = default;
  size_t size() const { return size_; }
  size_t offset() const { return offset_; }  // in elements, into the storage
  bool empty() const { return size_ == 0; }
  explicit operator bool() const { return storage_ != nullptr; }
  Tensor slice(size_t offset, size_t count) const;
  detail::Storage* storage() const { return storage_.get(); }
  const std::shared_ptr<detail::Storage>& shared_storage() const { return storage_; }
  const Backend* backend() const { return backend_; }

 private:
  friend class Backend;
  std::shared_ptr<detail::Storage> storage_;
  const Backend* backend_ = nullptr;
  size_t offset_ = 0, size_ = 0;
};

// The mesh data of the ARAP kernels, uploaded once (kernels_ref/arap_topology.hpp, ArapRingData): offset
// (n + 1 words) and two tables of 4 words per ring entry, `local` (a_kj, j) and `rhs` (g_kj, j).
struct ArapRingTensors {
  Tensor offset, local, rhs;
};

// The tables of L_p, uploaded once (kernels_ref/position_consistency.hpp, PositionConsistencyTables):
// neighbours (3 words per point), coef (4 floats per point), user_offset (n + 1 words), users (words).
struct PositionConsistencyTensors {
  Tensor neighbours, coef, user_offset, users;
};

// The blocked form of one sparse triangular walk (kernels_ref/arap_subst.hpp), uploaded once: what arap_subst
// runs. `blocks` is ArapSubstOp::blocks.
struct ArapSubstTensors {
  uint32_t blocks = 0;
  Tensor block_words, entry_words;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;  // "ref" or "vk"

  Tensor tensor(size_t n);                        // uninitialised contents
  Tensor tensor(std::span<const float> values);   // a copy of `values`
  // 32-bit words (indices) in a tensor, stored by their bits: for the index inputs of the ARAP operations.
  Tensor tensor_u32(std::span<const uint32_t> words);
  std::vector<uint32_t> read_u32(const Tensor& t);

  // Every operation checks its arguments (ownership, sizes, shapes: std::invalid_argument naming the
  // operation and the operand) here, once for both backends, then runs the backend's implementation.
  void write(Tensor& t, std::span<const float> values);  // values.size() == t.size()
  void read(const Tensor& t, std::span<float> values);   // waits for pending work
  std::vector<float> read(const Tensor& t);
  void fill(Tensor& t, float value);
  void copy(const Tensor& src, Tensor& dst);

  // C = alpha * op(A) * op(B) + beta * C (+ bias row), batched. beta == 0 never reads C.
  void gemm(const GemmOp& op, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias = nullptr);
  // y = f(a[, b]) element by element; see EwOp. y may alias a or b.
  void elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha = 1.0f);
  // Sums of a row-major rows x cols matrix over one axis, in a fixed order (reproducible).
  void reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y);

  // Layer normalisation (see LayerNormOp); mean and rstd receive one value per row.
  void layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta, Tensor& y,
                 Tensor& mean, Tensor& rstd);
  void layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& mean,
                          const Tensor& rstd, const Tensor& dy, Tensor& dx, Tensor& dgamma, Tensor& dbeta);
  // Row-wise softmax (see SoftmaxOp); keep may be null. y may not alias x.
  void softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y);
  void softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx);
  // One AdamW step on param in place, with its moment estimates m and v (see AdamWOp).
  void adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v);

  // Masked per-point distances and their gradient (see PointL2Op); mask has n entries, dist n, grad 3n.
  void point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask, Tensor& dist,
                Tensor& grad);

  // ARAP local step R = polar(Σ w (u_i − u_j)(v_i − v_j)ᵀ) per vertex and frame, and the global step's
  // right-hand side from R (see ArapOp for the layouts).
  // L_p per point and its gradient (see PositionConsistencyOp).
  void position_consistency(const PositionConsistencyOp& op, const PositionConsistencyTensors& tables, const Tensor& x,
                            Tensor& dist, Tensor& grad);
  void arap_local(const ArapOp& op, const ArapRingTensors& ring, const Tensor& U, Tensor& R);
  // L_s per frame (sum, count) and ∂(mean)/∂x (see SilhouetteLossOp); cameras frames × views × 28 floats (from a
  // multiple of 4), dt the distance transforms the records point into.
  void silhouette_loss(const SilhouetteLossOp& op, const Tensor& cameras, const Tensor& dt, const Tensor& x,
                       Tensor& loss, Tensor& grad);
  // Sinusoids of per-token coordinates into columns of a strided destination (see PositionalEncodingOp).
  void positional_encoding(const PositionalEncodingOp& op, const Tensor& coords, Tensor& dst);
  void arap_rhs(const ArapOp& op, const ArapRingTensors& ring, const Tensor& R, Tensor& rhs);
  // x[out_r] = (b[in_r] − Σ val·x[col]) · inv_diag row by row (see ArapSubstOp): the triangular solves of a
  // sparse Cholesky factor with many right-hand sides, in the blocked form of kernels_ref/arap_subst.hpp.
  // blocks: 24·op.blocks words, entries: 8 words per union entry (offsets % 4 == 0), the last block's end equal
  // to the number of entries. x may not overlap b.
  void arap_subst(const ArapSubstOp& op, const Tensor& blocks, const Tensor& entries, const Tensor& b, Tensor& x);

  // The tables of the operations above, built on the host from what their callers hold and uploaded to this
  // backend. Their layouts are the kernels', defined once with the references; building them here keeps the
  // library's other parts off kernels_ref/.
  // ARAP's ring form of a rest mesh (V: n×3, F: m×3, row-major, indices valid).
  ArapRingTensors arap_ring_tensors(int n, int m, const double* V, const int* F);
  // L_p's tables: for point j its three neighbours, their barycentric weights (3n) and eta (n).
  PositionConsistencyTensors position_consistency_tensors(uint32_t n, const std::vector<std::array<int, 3>>& neighbours,
                                                          const std::vector<double>& weights, const std::vector<double>& eta);
  // A row-form walk (4 words per row, 2 per entry: kernels_ref/arap_subst.hpp) over x rows < x_rows, blocked.
  ArapSubstTensors arap_subst_tensors(uint32_t rows, const uint32_t* row_words, const uint32_t* entry_words, uint32_t x_rows);

  // GaussianRat's rasteriser, stage by stage (ops.hpp "GaussianRat's rasteriser"; the composition is
  // include/ratbody/splat/rasterize.hpp). Words (indices, counts) travel in tensors by their bits; the device
  // trusts them, the `ref` backend checks the ones that index.
  void splat_project(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& opacity,
                     const Tensor& colour, Tensor& proj, Tensor& rect, Tensor& key, Tensor& count);
  void splat_scan(const SplatScanOp& op, const Tensor& in, const Tensor* index, Tensor& out);
  // values may be null (0 … n − 1); the outputs may not alias the inputs.
  void splat_sort(const SplatSortOp& op, const Tensor& keys, const Tensor* values, Tensor& keys_out, Tensor& values_out);
  void splat_expand(const SplatExpandOp& op, const Tensor& rect, const Tensor& order, const Tensor& offsets,
                    Tensor& tile, Tensor& gaussian);
  void splat_tile_ranges(const SplatTileRangesOp& op, const Tensor& sorted_tile, const Tensor& sorted_value,
                         const Tensor& gaussian, Tensor& ranges, Tensor& sorted_gaussian, Tensor& slot_of);
  void splat_rasterize(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                       const Tensor& sorted_gaussian, Tensor& image, Tensor& final_T, Tensor& last);
  void splat_rasterize_backward(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                                const Tensor& sorted_gaussian, const Tensor& final_T, const Tensor& last,
                                const Tensor& d_image, Tensor& slots);
  void splat_gather(const SplatGatherOp& op, const Tensor& order, const Tensor& offsets, const Tensor& slot_of,
                    const Tensor& slots, Tensor& grad);
  void splat_project_backward(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& count,
                              const Tensor& grad2d, Tensor& d_means, Tensor& d_covs, Tensor& d_opacity,
                              Tensor& d_colour);
  // Degree-1 SH colour (SplatShColourOp): colour 3n from means 3n, base 3n, sh1 9n; the backward writes d_base and
  // d_sh1 and adds to d_means (in and out).
  void splat_sh_colour(const SplatShColourOp& op, const Tensor& means, const Tensor& base, const Tensor& sh1,
                       Tensor& colour);
  void splat_sh_colour_backward(const SplatShColourOp& op, const Tensor& means, const Tensor& base, const Tensor& sh1,
                                const Tensor& d_colour, Tensor& d_base, Tensor& d_sh1, Tensor& d_means);
  // Densification's compaction (SplatCompactOp): dst (rows_out × cols) from src (n × cols), flags (2n words) and
  // their exclusive scan offsets (2n + 1 words); delta (n × cols) may be null. dst may not alias the inputs.
  void splat_compact(const SplatCompactOp& op, const Tensor& src, const Tensor& flags, const Tensor& offsets,
                     const Tensor* delta, Tensor& dst);
  // sums: 2 floats (Σ|x − y|, Σ SSIM); d_image may be null (the loss only).
  void splat_ssim(const SplatSsimOp& op, const Tensor& image, const Tensor& target, Tensor& sums, Tensor* d_image);

  // Wait until all submitted work is done.
  virtual void finish() = 0;

 protected:
  // What a backend implements; arguments are already checked, and gemm's op is resolved.
  virtual void run_write(Tensor& t, std::span<const float> values) = 0;
  virtual void run_read(const Tensor& t, std::span<float> values) = 0;
  virtual void run_fill(Tensor& t, float value) = 0;
  virtual void run_copy(const Tensor& src, Tensor& dst) = 0;
  virtual void run_gemm(const GemmOp& op, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias) = 0;
  virtual void run_elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha) = 0;
  virtual void run_reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) = 0;
  virtual void run_layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta,
                             Tensor& y, Tensor& mean, Tensor& rstd) = 0;
  virtual void run_layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma,
                                      const Tensor& mean, const Tensor& rstd, const Tensor& dy, Tensor& dx,
                                      Tensor& dgamma, Tensor& dbeta) = 0;
  virtual void run_softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y) = 0;
  virtual void run_softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx) = 0;
  virtual void run_adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v) = 0;
  virtual void run_point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask,
                            Tensor& dist, Tensor& grad) = 0;

  virtual void run_position_consistency(const PositionConsistencyOp& op, const PositionConsistencyTensors& tables,
                                        const Tensor& x, Tensor& dist, Tensor& grad) = 0;
  virtual void run_arap_local(const ArapOp& op, const ArapRingTensors& ring, const Tensor& U, Tensor& R) = 0;
  virtual void run_silhouette_loss(const SilhouetteLossOp& op, const Tensor& cameras, const Tensor& dt,
                                   const Tensor& x, Tensor& loss, Tensor& grad) = 0;
  virtual void run_positional_encoding(const PositionalEncodingOp& op, const Tensor& coords, Tensor& dst) = 0;
  virtual void run_arap_rhs(const ArapOp& op, const ArapRingTensors& ring, const Tensor& R, Tensor& rhs) = 0;
  virtual void run_arap_subst(const ArapSubstOp& op, const Tensor& rows, const Tensor& entries, const Tensor& b,
                              Tensor& x) = 0;

  virtual void run_splat_project(const SplatProjectOp& op, const Tensor& means, const Tensor& covs,
                                 const Tensor& opacity, const Tensor& colour, Tensor& proj, Tensor& rect, Tensor& key,
                                 Tensor& count) = 0;
  virtual void run_splat_scan(const SplatScanOp& op, const Tensor& in, const Tensor* index, Tensor& out) = 0;
  virtual void run_splat_sort(const SplatSortOp& op, const Tensor& keys, const Tensor* values, Tensor& keys_out,
                              Tensor& values_out) = 0;
  virtual void run_splat_expand(const SplatExpandOp& op, const Tensor& rect, const Tensor& order,
                                const Tensor& offsets, Tensor& tile, Tensor& gaussian) = 0;
  virtual void run_splat_tile_ranges(const SplatTileRangesOp& op, const Tensor& sorted_tile,
                                     const Tensor& sorted_value, const Tensor& gaussian, Tensor& ranges,
                                     Tensor& sorted_gaussian, Tensor& slot_of) = 0;
  virtual void run_splat_rasterize(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                                   const Tensor& sorted_gaussian, Tensor& image, Tensor& final_T, Tensor& last) = 0;
  virtual void run_splat_rasterize_backward(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                                            const Tensor& sorted_gaussian, const Tensor& final_T, const Tensor& last,
                                            const Tensor& d_image, Tensor& slots) = 0;
  virtual void run_splat_gather(const SplatGatherOp& op, const Tensor& order, const Tensor& offsets,
                                const Tensor& slot_of, const Tensor& slots, Tensor& grad) = 0;
  virtual void run_splat_project_backward(const SplatProjectOp& op, const Tensor& means, const Tensor& covs,
                                          const Tensor& count, const Tensor& grad2d, Tensor& d_means, Tensor& d_covs,
                                          Tensor& d_opacity, Tensor& d_colour) = 0;
  virtual void run_splat_ssim(const SplatSsimOp& op, const Tensor& image, const Tensor& target, Tensor& sums,
                              Tensor* d_image) = 0;
  virtual void run_splat_sh_colour(const SplatShColourOp& op, const Tensor& means, const Tensor& base,
                                   const Tensor& sh1, Tensor& colour) = 0;
  virtual void run_splat_sh_colour_backward(const SplatShColourOp& op, const Tensor& means, const Tensor& base,
                                            const Tensor& sh1, const Tensor& d_colour, Tensor& d_base, Tensor& d_sh1,
                                            Tensor& d_means) = 0;

  virtual void run_splat_compact(const SplatCompactOp& op, const Tensor& src, const Tensor& flags,
                                 const Tensor& offsets, const Tensor* delta, Tensor& dst) = 0;

  virtual std::shared_ptr<detail::Storage> allocate(size_t n) = 0;
  void check_owned(const Tensor& t, const char* what) const;
};

// "ref" or "vk" (the vk backend makes its own context unless one is given).
std::unique_ptr<Backend> make_backend(const std::string& name, std::shared_ptr<gpu::Context> context = nullptr);
std::unique_ptr<Backend> make_ref_backend();
std::unique_ptr<Backend> make_vk_backend(std::shared_ptr<gpu::Context> context = nullptr);

}  // namespace ratbody
