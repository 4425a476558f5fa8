#include <cmath>
#include <cstring>
#include <stdexcept>

#include "backend/checks.hpp"
#include "kernels_ref/arap_subst.hpp"
#include "kernels_ref/arap_topology.hpp"
#include "kernels_ref/position_consistency.hpp"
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

// ---- GaussianRat's rasteriser --------------------------------------------------------------------------

namespace {
void check_camera(const SplatCamera& c, const char* op) {
  auto bad = [&](const std::string& what) { throw std::invalid_argument(std::string(op) + ": camera " + what); };
  if (c.width == 0 || c.height == 0) bad("width and height must be positive (got " + std::to_string(c.width) + "x" + std::to_string(c.height) + ")");
  if (c.width > 16384 || c.height > 16384) bad("width and height must be at most 16384");
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy)) bad("fx and fy must be positive and finite");
  if (!std::isfinite(c.cx) || !std::isfinite(c.cy)) bad("cx and cy must be finite");
  for (double v : c.R) if (!std::isfinite(v)) bad("R must be finite");
  for (double v : c.t) if (!std::isfinite(v)) bad("t must be finite");
  if (!(c.near > 0) || !std::isfinite(c.near)) bad("near must be positive");
}
// Records (projected Gaussians, boxes, gradient slots) are read as vec4s by the kernels.
void check_aligned(const Tensor& t, const char* op, const char* what) {
  if (t.offset() % 4 != 0)
    throw std::invalid_argument(std::string(op) + ": " + what + " must start at a multiple of 4 floats (offset " +
                                std::to_string(t.offset()) + ")");
}
void check_raster(const SplatRasterizeOp& op, const char* name) {
  if (op.width == 0 || op.height == 0)
    throw std::invalid_argument(std::string(name) + ": width and height must be positive (got " + std::to_string(op.width) +
                                "x" + std::to_string(op.height) + ")");
  if (op.width > 16384 || op.height > 16384) throw std::invalid_argument(std::string(name) + ": width and height must be at most 16384");
}
}  // namespace

void Backend::splat_project(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& opacity,
                            const Tensor& colour, Tensor& proj, Tensor& rect, Tensor& key, Tensor& count) {
  const char* k = "splat_project";
  for (const Tensor* t : {&means, &covs, &opacity, &colour, (const Tensor*)&proj, (const Tensor*)&rect, (const Tensor*)&key,
                          (const Tensor*)&count})
    check_owned(*t, k);
  check_camera(op.camera, k);
  detail::need(means, 3ull * op.n, k, "means");
  detail::need(covs, 6ull * op.n, k, "covs");
  detail::need(opacity, op.n, k, "opacity");
  detail::need(colour, 3ull * op.n, k, "colour");
  detail::need(proj, uint64_t(kSplatRecordFloats) * op.n, k, "proj");
  detail::need(rect, 4ull * op.n, k, "rect");
  detail::need(key, op.n, k, "key");
  detail::need(count, op.n, k, "count");
  check_aligned(proj, k, "proj");
  check_aligned(rect, k, "rect");
  if (op.n == 0) return;
  run_splat_project(op, means, covs, opacity, colour, proj, rect, key, count);
}

void Backend::splat_scan(const SplatScanOp& op, const Tensor& in, const Tensor* index, Tensor& out) {
  const char* k = "splat_scan";
  check_owned(in, k);
  check_owned(out, k);
  if (index) check_owned(*index, k), detail::need(*index, op.n, k, "index");
  if (!index) detail::need(in, op.n, k, "in");
  detail::need(out, uint64_t(op.n) + 1, k, "out");
  run_splat_scan(op, in, index, out);
}

void Backend::splat_sort(const SplatSortOp& op, const Tensor& keys, const Tensor* values, Tensor& keys_out, Tensor& values_out) {
  const char* k = "splat_sort";
  for (const Tensor* t : {&keys, (const Tensor*)&keys_out, (const Tensor*)&values_out}) check_owned(*t, k);
  if (values) check_owned(*values, k), detail::need(*values, op.n, k, "values");
  if (op.bits == 0 || op.bits > 32) throw std::invalid_argument("splat_sort: bits must be in 1..32");
  detail::need(keys, op.n, k, "keys");
  detail::need(keys_out, op.n, k, "keys_out");
  detail::need(values_out, op.n, k, "values_out");
  if (keys_out.storage() == keys.storage() || values_out.storage() == keys.storage() ||
      (values && (keys_out.storage() == values->storage() || values_out.storage() == values->storage())))
    throw std::invalid_argument("splat_sort: the outputs may not share storage with the inputs");
  if (op.n == 0) return;
  run_splat_sort(op, keys, values, keys_out, values_out);
}

void Backend::splat_expand(const SplatExpandOp& op, const Tensor& rect, const Tensor& order, const Tensor& offsets,
                           Tensor& tile, Tensor& gaussian) {
  const char* k = "splat_expand";
  for (const Tensor* t : {&rect, &order, &offsets, (const Tensor*)&tile, (const Tensor*)&gaussian}) check_owned(*t, k);
  detail::need(rect, 4ull * op.n, k, "rect");
  detail::need(order, op.n, k, "order");
  detail::need(offsets, uint64_t(op.n) + 1, k, "offsets");
  detail::need(tile, op.intersections, k, "tile");
  detail::need(gaussian, op.intersections, k, "gaussian");
  check_aligned(rect, k, "rect");
  if (op.n == 0 || op.intersections == 0) return;
  run_splat_expand(op, rect, order, offsets, tile, gaussian);
}

void Backend::splat_tile_ranges(const SplatTileRangesOp& op, const Tensor& sorted_tile, const Tensor& sorted_value,
                                const Tensor& gaussian, Tensor& ranges, Tensor& sorted_gaussian, Tensor& slot_of) {
  const char* k = "splat_tile_ranges";
  for (const Tensor* t : {&sorted_tile, &sorted_value, &gaussian, (const Tensor*)&ranges, (const Tensor*)&sorted_gaussian,
                          (const Tensor*)&slot_of})
    check_owned(*t, k);
  if (op.tiles == 0) throw std::invalid_argument("splat_tile_ranges: tiles must be positive");
  detail::need(sorted_tile, op.intersections, k, "sorted_tile");
  detail::need(sorted_value, op.intersections, k, "sorted_value");
  detail::need(gaussian, op.intersections, k, "gaussian");
  detail::need(ranges, 2ull * op.tiles, k, "ranges");
  detail::need(sorted_gaussian, op.intersections, k, "sorted_gaussian");
  detail::need(slot_of, op.intersections, k, "slot_of");
  run_splat_tile_ranges(op, sorted_tile, sorted_value, gaussian, ranges, sorted_gaussian, slot_of);
}

void Backend::splat_rasterize(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                              const Tensor& sorted_gaussian, Tensor& image, Tensor& final_T, Tensor& last) {
  const char* k = "splat_rasterize";
  for (const Tensor* t : {&proj, &ranges, &sorted_gaussian, (const Tensor*)&image, (const Tensor*)&final_T, (const Tensor*)&last})
    check_owned(*t, k);
  check_raster(op, k);
  const uint64_t px = uint64_t(op.width) * op.height, tiles = uint64_t(op.tiles_x()) * op.tiles_y();
  detail::need(ranges, 2 * tiles, k, "ranges");
  detail::need(sorted_gaussian, op.intersections, k, "sorted_gaussian");
  detail::need(image, 3 * px, k, "image");
  detail::need(final_T, px, k, "final_T");
  detail::need(last, px, k, "last");
  check_aligned(proj, k, "proj");
  run_splat_rasterize(op, proj, ranges, sorted_gaussian, image, final_T, last);
}

void Backend::splat_rasterize_backward(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                                       const Tensor& sorted_gaussian, const Tensor& final_T, const Tensor& last,
                                       const Tensor& d_image, Tensor& slots) {
  const char* k = "splat_rasterize_backward";
  for (const Tensor* t : {&proj, &ranges, &sorted_gaussian, &final_T, &last, &d_image, (const Tensor*)&slots}) check_owned(*t, k);
  check_raster(op, k);
  const uint64_t px = uint64_t(op.width) * op.height, tiles = uint64_t(op.tiles_x()) * op.tiles_y();
  detail::need(ranges, 2 * tiles, k, "ranges");
  detail::need(sorted_gaussian, op.intersections, k, "sorted_gaussian");
  detail::need(final_T, px, k, "final_T");
  detail::need(last, px, k, "last");
  detail::need(d_image, 3 * px, k, "d_image");
  detail::need(slots, uint64_t(kSplatRecordFloats) * op.intersections, k, "slots");
  check_aligned(proj, k, "proj");
  check_aligned(slots, k, "slots");
  if (op.intersections == 0) return;
  run_splat_rasterize_backward(op, proj, ranges, sorted_gaussian, final_T, last, d_image, slots);
}

void Backend::splat_gather(const SplatGatherOp& op, const Tensor& order, const Tensor& offsets, const Tensor& slot_of,
                           const Tensor& slots, Tensor& grad) {
  const char* k = "splat_gather";
  for (const Tensor* t : {&order, &offsets, &slot_of, &slots, (const Tensor*)&grad}) check_owned(*t, k);
  detail::need(order, op.n, k, "order");
  detail::need(offsets, uint64_t(op.n) + 1, k, "offsets");
  detail::need(slot_of, op.intersections, k, "slot_of");
  detail::need(slots, uint64_t(kSplatRecordFloats) * op.intersections, k, "slots");
  detail::need(grad, uint64_t(kSplatRecordFloats) * op.n, k, "grad");
  check_aligned(slots, k, "slots");
  check_aligned(grad, k, "grad");
  if (op.n == 0) return;
  run_splat_gather(op, order, offsets, slot_of, slots, grad);
}

void Backend::splat_project_backward(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& count,
                                     const Tensor& grad2d, Tensor& d_means, Tensor& d_covs, Tensor& d_opacity,
                                     Tensor& d_colour) {
  const char* k = "splat_project_backward";
  for (const Tensor* t : {&means, &covs, &count, &grad2d, (const Tensor*)&d_means, (const Tensor*)&d_covs,
                          (const Tensor*)&d_opacity, (const Tensor*)&d_colour})
    check_owned(*t, k);
  check_camera(op.camera, k);
  detail::need(means, 3ull * op.n, k, "means");
  detail::need(covs, 6ull * op.n, k, "covs");
  detail::need(count, op.n, k, "count");
  detail::need(grad2d, uint64_t(kSplatRecordFloats) * op.n, k, "grad2d");
  detail::need(d_means, 3ull * op.n, k, "d_means");
  detail::need(d_covs, 6ull * op.n, k, "d_covs");
  detail::need(d_opacity, op.n, k, "d_opacity");
  detail::need(d_colour, 3ull * op.n, k, "d_colour");
  check_aligned(grad2d, k, "grad2d");
  if (op.n == 0) return;
  run_splat_project_backward(op, means, covs, count, grad2d, d_means, d_covs, d_opacity, d_colour);
}

void Backend::splat_ssim(const SplatSsimOp& op, const Tensor& image, const Tensor& target, Tensor& sums, Tensor* d_image) {
  const char* k = "splat_ssim";
  for (const Tensor* t : {&image, &target, (const Tensor*)&sums}) check_owned(*t, k);
  if (d_image) check_owned(*d_image, k);
  if (op.width == 0 || op.height == 0)
    throw std::invalid_argument("splat_ssim: width and height must be positive (got " + std::to_string(op.width) + "x" +
                                std::to_string(op.height) + ")");
  if (op.width > 16384 || op.height > 16384) throw std::invalid_argument("splat_ssim: width and height must be at most 16384");
  const uint64_t n = 3ull * op.width * op.height;
  if (image.size() != n) throw std::invalid_argument("splat_ssim: image holds " + std::to_string(image.size()) + " values, width·height·3 = " + std::to_string(n));
  if (target.size() != n) throw std::invalid_argument("splat_ssim: target holds " + std::to_string(target.size()) + " values, width·height·3 = " + std::to_string(n));
  detail::need(sums, 2, k, "sums");
  if (d_image && d_image->size() != n) throw std::invalid_argument("splat_ssim: d_image holds " + std::to_string(d_image->size()) + " values, needs " + std::to_string(n));
  run_splat_ssim(op, image, target, sums, d_image);
}

namespace {
void check_centre(const SplatShColourOp& op, const char* k) {
  for (double c : op.centre)
    if (!std::isfinite(c)) throw std::invalid_argument(std::string(k) + ": the camera centre must be finite");
}
}  // namespace

void Backend::splat_sh_colour(const SplatShColourOp& op, const Tensor& means, const Tensor& base, const Tensor& sh1,
                              Tensor& colour) {
  const char* k = "splat_sh_colour";
  for (const Tensor* t : {&means, &base, &sh1, (const Tensor*)&colour}) check_owned(*t, k);
  check_centre(op, k);
  detail::need(means, 3ull * op.n, k, "means");
  detail::need(base, 3ull * op.n, k, "base");
  detail::need(sh1, 9ull * op.n, k, "sh1");
  detail::need(colour, 3ull * op.n, k, "colour");
  if (op.n == 0) return;
  run_splat_sh_colour(op, means, base, sh1, colour);
}

void Backend::splat_sh_colour_backward(const SplatShColourOp& op, const Tensor& means, const Tensor& base,
                                       const Tensor& sh1, const Tensor& d_colour, Tensor& d_base, Tensor& d_sh1,
                                       Tensor& d_means) {
  const char* k = "splat_sh_colour_backward";
  for (const Tensor* t : {&means, &base, &sh1, &d_colour, (const Tensor*)&d_base, (const Tensor*)&d_sh1,
                          (const Tensor*)&d_means})
    check_owned(*t, k);
  check_centre(op, k);
  detail::need(means, 3ull * op.n, k, "means");
  detail::need(base, 3ull * op.n, k, "base");
  detail::need(sh1, 9ull * op.n, k, "sh1");
  detail::need(d_colour, 3ull * op.n, k, "d_colour");
  detail::need(d_base, 3ull * op.n, k, "d_base");
  detail::need(d_sh1, 9ull * op.n, k, "d_sh1");
  detail::need(d_means, 3ull * op.n, k, "d_means");
  if (op.n == 0) return;
  run_splat_sh_colour_backward(op, means, base, sh1, d_colour, d_base, d_sh1, d_means);
}

void Backend::splat_compact(const SplatCompactOp& op, const Tensor& src, const Tensor& flags, const Tensor& offsets,
                            const Tensor* delta, Tensor& dst) {
  const char* k = "splat_compact";
  for (const Tensor* t : {&src, &flags, &offsets, (const Tensor*)&dst}) check_owned(*t, k);
  if (delta) check_owned(*delta, k);
  // The kernel loops over a row's columns (lavapipe's loop limit, shaders/limits.glsl).
  if (op.cols == 0 || op.cols > 32768) throw std::invalid_argument("splat_compact: cols must be in 1..32768");
  if (op.n > (UINT32_MAX - 1) / 2) throw std::invalid_argument("splat_compact: n must be below 2^31");
  if (op.rows_out > 2ull * op.n) throw std::invalid_argument("splat_compact: rows_out exceeds 2n");
  detail::need(src, uint64_t(op.n) * op.cols, k, "src");
  detail::need(flags, 2ull * op.n, k, "flags");
  detail::need(offsets, 2ull * op.n + 1, k, "offsets");
  if (delta) detail::need(*delta, uint64_t(op.n) * op.cols, k, "delta");
  detail::need(dst, uint64_t(op.rows_out) * op.cols, k, "dst");
  if (dst.storage() == src.storage() || dst.storage() == flags.storage() || dst.storage() == offsets.storage() ||
      (delta && dst.storage() == delta->storage()))
    throw std::invalid_argument("splat_compact: dst may not alias an input");
  if (op.n == 0 || op.rows_out == 0) return;
  run_splat_compact(op, src, flags, offsets, delta, dst);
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

ArapRingTensors Backend::arap_ring_tensors(int n, int m, const double* V, const int* F) {
  const ref::ArapRingData<float> ring = ref::arap_ring<float>(n, m, V, F);
  return {tensor_u32(ring.offset), tensor(ring.local), tensor(ring.rhs)};
}

PositionConsistencyTensors Backend::position_consistency_tensors(uint32_t n, const std::vector<std::array<int, 3>>& neighbours,
                                                                 const std::vector<double>& weights, const std::vector<double>& eta) {
  const ref::PositionConsistencyTables t = ref::position_consistency_tables(n, neighbours, weights, eta);
  return {tensor_u32(t.neighbours), tensor(t.coef), tensor_u32(t.user_offset), tensor_u32(t.users)};
}

ArapSubstTensors Backend::arap_subst_tensors(uint32_t rows, const uint32_t* row_words, const uint32_t* entry_words, uint32_t x_rows) {
  const ref::ArapSubstBlocks b = ref::arap_subst_blocks(rows, row_words, entry_words, x_rows);
  return {b.blocks, tensor_u32(b.block_words), tensor_u32(b.entry_words)};
}

}  // namespace ratbody
