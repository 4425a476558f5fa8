// The `vk` backend: tensors in Vulkan buffers, operations recorded as kernel dispatches and submitted
// when a result is read (or finish() is called).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "backend/env_knobs.hpp"
#include "gpu/buffer.hpp"
#include "gpu/pipeline.hpp"
#include "gpu/recorder.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/error.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody {
namespace {

using gpu::Buffer;

struct DeviceStorage : detail::Storage {
  std::shared_ptr<Buffer> buffer;
};

// GEMM tiles by device kind: chosen by measurement (bench/RESULTS.md).
struct GemmTile {
  uint32_t lx, tm, tn;
};
// RATBODY_GEMM_TILE=LX,TM,TN overrides the choice (for tuning on a new device).
GemmTile gemm_tile(const gpu::DeviceInfo& info) {
  if (const char* env = std::getenv("RATBODY_GEMM_TILE")) {
    GemmTile t{};
    if (std::sscanf(env, "%u,%u,%u", &t.lx, &t.tm, &t.tn) == 3 && t.lx && t.tm && t.tn && t.lx <= info.max_workgroup_invocations)
      return t;
    throw InputError("RATBODY_GEMM_TILE must be LX,TM,TN (positive integers), got '" + std::string(env) + "'");
  }
  if (info.type == "cpu") return {8, 16, 2};  // lavapipe: measured best of LX 8-32, TM 4-32, TN 1-8 (bench/RESULTS.md)
  return {64, 4, 4};
}

// Longest loop one invocation may run (shaders/limits.glsl: lavapipe ends loops past 65535 iterations).
constexpr uint32_t kMaxLoopIterations = 32768;

uint32_t ceil_div(uint64_t a, uint64_t b) { return static_cast<uint32_t>((a + b - 1) / b); }

uint32_t u32(uint64_t v, const char* what) {
  if (v > 0xffffffffull) throw std::invalid_argument(std::string(what) + " exceeds 32-bit indexing");
  return static_cast<uint32_t>(v);
}

class VkBackend final : public Backend {
 public:
  explicit VkBackend(std::shared_ptr<gpu::Context> ctx)
      : ctx_(ctx ? std::move(ctx) : std::make_shared<gpu::Context>()), dev_(ctx_->impl()), rec_(dev_) {
    tile_ = gemm_tile(dev_.info);
    // Lanes share A through subgroupShuffle only when a workgroup is exactly one subgroup.
    share_a_ok_ = dev_.info.subgroup_shuffle && tile_.lx == dev_.info.subgroup_size &&
                  !detail::env_switch("RATBODY_GEMM_NO_SHARE");
    group_ = std::min<uint32_t>(64, dev_.info.max_workgroup_invocations);
    // Tuning overrides, read and checked once (docs/kernels.md, "Environment knobs"): the values the shaders take.
    arap_fb_knob_ = detail::env_choice("RATBODY_ARAP_FB", {1, 4, 8});
    subst_tc_knob_ = detail::env_choice("RATBODY_ARAP_SUBST_TC", {1, 2, 4, 8, 12, 16});
  }
  ~VkBackend() override {
    try {
      rec_.submit_and_wait();
    } catch (...) {
    }
  }

  std::string name() const override { return "vk"; }

  void run_write(Tensor& t, std::span<const float> v) override {
    auto& buf = buffer(t);
    rec_.submit_and_wait();  // earlier work may still read this buffer
    if (buf->host_visible()) {
      std::memcpy(static_cast<float*>(buf->mapped()) + t.offset(), v.data(), v.size_bytes());
      return;
    }
    auto staging = std::make_shared<Buffer>(dev_, v.size_bytes(), true);
    std::memcpy(staging->mapped(), v.data(), v.size_bytes());
    rec_.copy(staging, 0, buf, t.offset() * 4, v.size_bytes());
    rec_.submit_and_wait();
  }

  void run_read(const Tensor& t, std::span<float> v) override {
    auto& buf = buffer(t);
    if (buf->host_visible()) {
      rec_.submit_and_wait();
      std::memcpy(v.data(), static_cast<const float*>(buf->mapped()) + t.offset(), v.size_bytes());
      return;
    }
    auto staging = std::make_shared<Buffer>(dev_, v.size_bytes(), true);
    rec_.copy(buf, t.offset() * 4, staging, 0, v.size_bytes());
    rec_.submit_and_wait();
    std::memcpy(v.data(), staging->mapped(), v.size_bytes());
  }

  void run_fill(Tensor& t, float value) override {
    rec_.fill(buffer(t), t.offset() * 4, t.size() * 4, gpu::spec_word(value));
  }

  void run_copy(const Tensor& src, Tensor& dst) override {
    rec_.copy(buffer(src), src.offset() * 4, buffer(dst), dst.offset() * 4, src.size() * 4);
  }

  void run_gemm(const GemmOp& r, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias) override {
    if (r.M == 0 || r.N == 0) return;
    // An invocation loops over K (limits.glsl): longer products run as several passes over K-chunks,
    // the later ones accumulating into C (beta = 1), in a fixed order.
    for (uint32_t k0 = 0; k0 < r.K || k0 == 0; k0 += kMaxLoopIterations) {
      GemmOp part = r;
      part.K = std::min(kMaxLoopIterations, r.K - k0);
      if (k0 > 0) part.beta = 1.0f;
      const uint64_t a_skip = r.trans_a ? uint64_t(k0) * r.lda : k0, b_skip = r.trans_b ? k0 : uint64_t(k0) * r.ldb;
      gemm_pass(part, a, a_skip, b, b_skip, c, k0 == 0 ? bias : nullptr);
      if (r.K == 0) break;
    }
  }

  void gemm_pass(const GemmOp& r, const Tensor& a, uint64_t a_skip, const Tensor& b, uint64_t b_skip, Tensor& c,
                 const Tensor* bias) {
    const bool vec4 = vec4_ok(r, a.offset() + a_skip, b.offset() + b_skip);
    const bool share_a = vec4 && !r.trans_a && share_a_ok_;
    const uint32_t spec[] = {tile_.lx, tile_.tm, tile_.tn, r.trans_a, r.trans_b, vec4, share_a};
    auto& pipe = gpu::pipeline(dev_, "gemm", spec);
    struct {
      uint32_t M, N, K, lda, ldb, ldc, off_a, off_b, off_c, off_bias, stride_a, stride_b, stride_c;
      float alpha, beta;
      uint32_t flags, row0;
    } push{};
    push.M = r.M, push.N = r.N, push.K = r.K, push.lda = r.lda, push.ldb = r.ldb, push.ldc = r.ldc;
    push.stride_a = u32(r.stride_a, "gemm stride_a");
    push.stride_b = u32(r.stride_b, "gemm stride_b");
    push.stride_c = u32(r.stride_c, "gemm stride_c");
    push.alpha = r.alpha, push.beta = r.beta;
    push.flags = (bias ? 1u : 0u) | (r.beta != 0.0f ? 2u : 0u);
    push.off_bias = bias ? u32(bias->offset(), "gemm bias offset") : 0;
    const std::shared_ptr<Buffer> bindings[] = {buffer(a), buffer(b), buffer(c), bias ? buffer(*bias) : nullptr};

    const auto& maxc = dev_.info.max_workgroup_count;
    const uint32_t gx = ceil_div(r.N, uint64_t(tile_.lx) * tile_.tn * 4);
    const uint32_t rows_per_dispatch = std::min<uint64_t>(maxc[1], 65535) * tile_.tm;  // a 3D split: its own loop
    const uint32_t batch_per_dispatch = std::min<uint32_t>(maxc[2], 65535);
    // Split over batch and rows so that no dispatch exceeds the workgroup-count limits.
    for (uint32_t s0 = 0; s0 < r.batch; s0 += batch_per_dispatch) {
      const uint32_t nb = std::min(batch_per_dispatch, r.batch - s0);
      push.off_a = u32(a.offset() + a_skip + uint64_t(s0) * r.stride_a, "gemm A offset");
      push.off_b = u32(b.offset() + b_skip + uint64_t(s0) * r.stride_b, "gemm B offset");
      push.off_c = u32(c.offset() + uint64_t(s0) * r.stride_c, "gemm C offset");
      for (uint32_t m0 = 0; m0 < r.M; m0 += rows_per_dispatch) {
        push.row0 = m0;
        const uint32_t gy = ceil_div(std::min(rows_per_dispatch, r.M - m0), tile_.tm);
        rec_.dispatch(pipe, bindings, &push, sizeof push, gx, gy, nb);
      }
    }
  }

  void run_elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha) override {
    const bool vec4 = y.size() % 4 == 0 && a.offset() % 4 == 0 && y.offset() % 4 == 0 && (!b || b->offset() % 4 == 0);
    const uint32_t spec[] = {group_, static_cast<uint32_t>(op), vec4};
    auto& pipe = gpu::pipeline(dev_, "elementwise", spec);
    struct {
      uint32_t n, off_a, off_b, off_y;
      float alpha;
      uint32_t base;
    } push{u32(y.size(), "elementwise size"), u32(a.offset(), "offset"), b ? u32(b->offset(), "offset") : 0,
           u32(y.offset(), "offset"), alpha, 0};
    const std::shared_ptr<Buffer> bindings[] = {buffer(a), b ? buffer(*b) : nullptr, buffer(y)};
    dispatch_split(pipe, bindings, push, &decltype(push)::base, vec4 ? y.size() / 4 : y.size());
  }

  void run_reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) override {
    if (rows == 0 || cols == 0) {
      if (axis == ReduceAxis::rows ? cols : rows) {
        Tensor out = y.slice(0, axis == ReduceAxis::rows ? cols : rows);
        fill(out, 0.0f);
      }
      return;
    }
    if (axis == ReduceAxis::rows)
      reduce_rows(rows, cols, buffer(x), x.offset(), buffer(y), y.offset());
    else
      reduce_cols(rows, cols, x, y);
  }

  void run_layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta, Tensor& y,
                 Tensor& mean, Tensor& rstd) override {
    const bool vec4 = op.cols % 4 == 0 && x.offset() % 4 == 0 && gamma.offset() % 4 == 0 && beta.offset() % 4 == 0 &&
                      y.offset() % 4 == 0;
    const uint32_t spec[] = {group_, vec4};
    struct {
      uint32_t rows, cols, off_x, off_g, off_b, off_y, off_mean, off_rstd, row0;
      float eps;
    } push{op.rows, op.cols, off(x), off(gamma), off(beta), off(y), off(mean), off(rstd), 0, op.eps};
    const std::shared_ptr<Buffer> b[] = {buffer(x), buffer(gamma), buffer(beta), buffer(y), buffer(mean), buffer(rstd)};
    dispatch_rows(gpu::pipeline(dev_, "layernorm", spec), b, push, op.rows);
  }

  void run_layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& mean,
                          const Tensor& rstd, const Tensor& dy, Tensor& dx, Tensor& dgamma, Tensor& dbeta) override {
    auto xdy = std::make_shared<Buffer>(dev_, uint64_t(op.rows) * op.cols * sizeof(float) + 16);
    const uint32_t spec[] = {group_};
    struct {
      uint32_t rows, cols, off_x, off_g, off_mean, off_rstd, off_dy, off_dx, row0;
    } push{op.rows, op.cols, off(x), off(gamma), off(mean), off(rstd), off(dy), off(dx), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(x), buffer(gamma), buffer(mean), buffer(rstd), buffer(dy), buffer(dx), xdy};
    dispatch_rows(gpu::pipeline(dev_, "layernorm_bwd", spec), b, push, op.rows);
    // Parameter gradients: column sums over the rows, in a fixed order.
    reduce_rows(op.rows, op.cols, xdy, 0, buffer(dgamma), dgamma.offset());
    reduce_rows(op.rows, op.cols, buffer(dy), dy.offset(), buffer(dbeta), dbeta.offset());
  }

  void run_softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y) override {
    const uint32_t spec[] = {group_};
    struct {
      uint32_t rows, cols, off_x, off_keep, off_y, rows_per_mask, row0;
      float scale;
    } push{op.rows, op.cols, off(x), keep ? off(*keep) : 0, off(y), keep ? op.rows_per_mask : 0, 0, op.scale};
    const std::shared_ptr<Buffer> b[] = {buffer(x), keep ? buffer(*keep) : nullptr, buffer(y)};
    dispatch_rows(gpu::pipeline(dev_, "softmax", spec), b, push, op.rows);
  }

  void run_softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx) override {
    const uint32_t spec[] = {group_};
    struct {
      uint32_t rows, cols, off_y, off_dy, off_dx, row0;
      float scale;
    } push{op.rows, op.cols, off(y), off(dy), off(dx), 0, op.scale};
    const std::shared_ptr<Buffer> b[] = {buffer(y), buffer(dy), buffer(dx)};
    dispatch_rows(gpu::pipeline(dev_, "softmax_bwd", spec), b, push, op.rows);
  }

  void run_adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v) override {
    const double bc1 = 1.0 - std::pow(double(op.beta1), op.step), bc2 = 1.0 - std::pow(double(op.beta2), op.step);
    const uint32_t spec[] = {group_};
    struct {
      uint32_t n, off_p, off_g, off_m, off_v, row0;
      float lr, beta1, beta2, eps, weight_decay, bc1, bc2;
    } push{u32(param.size(), "adamw size"), off(param), off(grad), off(m), off(v), 0, op.lr, op.beta1, op.beta2,
           op.eps, op.weight_decay, float(bc1), float(bc2)};
    const std::shared_ptr<Buffer> b[] = {buffer(param), buffer(grad), buffer(m), buffer(v)};
    dispatch_rows(gpu::pipeline(dev_, "adamw", spec), b, push, push.n);
  }

  void run_point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask, Tensor& dist,
                Tensor& grad) override {
    const uint32_t spec[] = {group_};
    struct {
      uint32_t n, off_p, off_t, off_m, off_d, off_g, row0;
      float scale;
    } push{op.n, off(pred), off(target), off(mask), off(dist), off(grad), 0, op.scale};
    const std::shared_ptr<Buffer> b[] = {buffer(pred), buffer(target), buffer(mask), buffer(dist), buffer(grad)};
    dispatch_rows(gpu::pipeline(dev_, "point_l2", spec), b, push, op.n);
  }

  void run_position_consistency(const PositionConsistencyOp& op, const PositionConsistencyTensors& t, const Tensor& x,
                                Tensor& dist, Tensor& grad) override {
    // The four gradient contributions of every term, then their sums per point (no atomics).
    auto terms = std::make_shared<Buffer>(dev_, uint64_t(op.frames) * op.n * 16 * sizeof(float) + 16);
    const uint32_t spec[] = {group_};
    const uint32_t count = u32(uint64_t(op.frames) * op.n, "position_consistency points");
    struct {
      uint32_t frames, n, off_nb, off_coef4, off_x, off_d, row0;
      float scale;
    } push{op.frames, op.n, off(t.neighbours), off(t.coef) / 4, off(x), off(dist), 0, op.scale};
    const std::shared_ptr<Buffer> b[] = {buffer(t.neighbours), buffer(t.coef), buffer(x), buffer(dist), terms};
    dispatch_rows(gpu::pipeline(dev_, "position_consistency", spec), b, push, count);
    struct {
      uint32_t frames, n, off_offset, off_users, off_g, row0;
    } gpush{op.frames, op.n, off(t.user_offset), off(t.users), off(grad), 0};
    const std::shared_ptr<Buffer> g[] = {buffer(t.user_offset), buffer(t.users), terms, buffer(grad)};
    dispatch_rows(gpu::pipeline(dev_, "position_consistency_gather", spec), g, gpush, count);
  }

  void run_silhouette_loss(const SilhouetteLossOp& op, const Tensor& cameras, const Tensor& dt, const Tensor& x,
                           Tensor& loss, Tensor& grad) override {
    // Per (frame, point) over the views, then per frame over the points (a workgroup of 64 each; no atomics).
    auto sums = std::make_shared<Buffer>(dev_, uint64_t(op.frames) * op.n * 2 * sizeof(float) + 16);
    const uint32_t spec[] = {group_};
    const uint32_t count = u32(uint64_t(op.frames) * op.n, "silhouette_loss points");
    struct {
      uint32_t frames, n, views, off_cam4, off_dt, off_x, off_g, row0;
    } push{op.frames, op.n, op.views, off(cameras) / 4, off(dt), off(x), off(grad), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(cameras), buffer(dt), buffer(x), sums, buffer(grad)};
    dispatch_rows(gpu::pipeline(dev_, "silhouette_loss", spec), b, push, count);
    struct {
      uint32_t frames, n, off_l, off_g, frame0;
    } rpush{op.frames, op.n, off(loss), off(grad), 0};
    const std::shared_ptr<Buffer> r[] = {sums, buffer(loss), buffer(grad)};
    // One workgroup per frame.
    dispatch_split(gpu::pipeline(dev_, "silhouette_loss_reduce", {}), r, rpush, &decltype(rpush)::frame0, op.frames, 1);
  }

  void run_positional_encoding(const PositionalEncodingOp& op, const Tensor& coords, Tensor& dst) override {
    const uint32_t spec[] = {group_};
    struct {
      uint32_t tokens, E, L, rows, stride, column, off_phi, off_y, row0;
    } push{op.tokens, op.coords, op.frequencies, op.rows, op.stride, op.column, off(coords), off(dst), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(coords), buffer(dst)};
    dispatch_rows(gpu::pipeline(dev_, "positional_encoding", spec), b, push,
                  u32(uint64_t(op.rows) * op.coords * op.frequencies, "positional_encoding items"));
  }

  void run_arap_local(const ArapOp& op, const ArapRingTensors& ring, const Tensor& U, Tensor& R) override {
    arap_pass("arap_local", op, ring.offset, ring.local, U, R);
  }
  void run_arap_rhs(const ArapOp& op, const ArapRingTensors& ring, const Tensor& R, Tensor& rhs) override {
    arap_pass("arap_rhs", op, ring.offset, ring.rhs, R, rhs);
  }

  void run_arap_subst(const ArapSubstOp& op, const Tensor& rows, const Tensor& entries, const Tensor& b,
                      Tensor& x) override {
    const bool vec4 = op.k % 4 == 0 && b.offset() % 4 == 0 && x.offset() % 4 == 0;
    const uint32_t groups = vec4 ? op.k / 4 : op.k;
    // A sequential walk per column group: on lavapipe a workgroup of one SIMD width lets small batches
    // (few column groups) still spread over the worker threads.
    const uint32_t local = dev_.info.type == "cpu" ? 8 : group_;
    // Column groups per invocation, as many as leave at least 16 invocations (two lavapipe workgroups of 8,
    // one per worker thread): on lavapipe a loop iteration's fixed cost (the entry's loads, the loop's mask
    // bookkeeping) is shared by tc x loads. Measured on the rat's forward walk, k = 2304, loaded 2-core VM
    // (process CPU per walk): tc = 2, 4, 8, 12, 16 took 527, 251, 98, 60, 55 ms. RATBODY_ARAP_SUBST_TC overrides.
    uint32_t tc = 1;
    if (vec4)
      for (uint32_t c : {16u, 8u, 4u, 2u})
        if (groups / c >= 16) {
          tc = c;
          break;
        }
    if (subst_tc_knob_ && vec4) tc = *subst_tc_knob_;
    const uint32_t spec[] = {local, vec4, tc};
    auto& pipe = gpu::pipeline(dev_, "arap_subst", spec);
    struct {
      uint32_t nblocks, k, off_blocks4, off_ent4, off_b, off_x, t0, t1, groups;
    } push{op.blocks, op.k, off(rows) / 4, off(entries) / 4, off(b), off(x), 0, 0, groups};
    const std::shared_ptr<Buffer> bindings[] = {buffer(rows), buffer(entries), buffer(b), buffer(x)};
    const uint64_t items = entries.size() / 8 + op.blocks;  // one per union entry, one per block (the finish)
    const uint32_t gx = ceil_div(ceil_div(groups, tc), local);
    if (gx > max_groups_x())
      throw std::invalid_argument("arap_subst: too many right-hand sides for one dispatch");
    // Chunks of items (limits.glsl): the driver may keep the loops over the TC column groups as loops, and then
    // counts their iterations too: an entry costs up to 1 + TC, a block's finish up to 5 + 14 TC (its zeroing,
    // rows and their earlier rows). So a chunk holds kMaxLoopIterations / (5 + 14 TC) items; it walks the
    // blocks that start in it and may run past t1 by the last block's entries, which with the bisection stays
    // below the driver's limit. (With a chunk of kMaxLoopIterations items, TC >= 2 walks of the rat ended early.)
    const uint64_t chunk = std::max<uint64_t>(1, kMaxLoopIterations / (5 + 14 * tc));
    for (uint64_t t0 = 0; t0 < items; t0 += chunk) {
      push.t0 = u32(t0, "arap_subst items");
      push.t1 = u32(std::min<uint64_t>(items, t0 + chunk), "arap_subst items");
      rec_.dispatch(pipe, bindings, &push, sizeof push, gx);
    }
  }

  // ---- GaussianRat's rasteriser (shaders/splat_*.comp; docs/kernels.md, "Splat kernels") ----

  // Camera push constants of splat_project and splat_project_backward (floats), then the offsets; the clamp's
  // intervals are the camera's (the full image's for a crop: SplatCamera::clamp_range_x / _y).
  struct SplatCameraPush {
    float R[9], t[3], fx, fy, cx, cy, near, lo_x, hi_x, lo_y, hi_y;
  };
  static SplatCameraPush splat_camera_push(const SplatCamera& c) {
    SplatCameraPush p{};
    for (int i = 0; i < 9; ++i) p.R[i] = float(c.R[i]);
    for (int i = 0; i < 3; ++i) p.t[i] = float(c.t[i]);
    p.fx = float(c.fx), p.fy = float(c.fy), p.cx = float(c.cx), p.cy = float(c.cy), p.near = float(c.near);
    const SplatClampRange lx = c.clamp_range_x(), ly = c.clamp_range_y();
    p.lo_x = float(lx.lo), p.hi_x = float(lx.hi), p.lo_y = float(ly.lo), p.hi_y = float(ly.hi);
    return p;
  }
  static uint32_t off4(const Tensor& t, const char* what) {
    if (t.offset() % 4 != 0) throw std::invalid_argument(std::string(what) + " must start at a multiple of 4 floats");
    return u32(t.offset() / 4, what);
  }
  // One invocation per item (the splat kernels' push constants say where a dispatch starts in `base`).
  template <class Push>
  void dispatch_items(gpu::Pipeline& pipe, std::span<const std::shared_ptr<Buffer>> bindings, Push push, uint64_t items) {
    dispatch_split(pipe, bindings, push, &Push::base, items);
  }

  void run_splat_project(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& opacity,
                         const Tensor& colour, Tensor& proj, Tensor& rect, Tensor& key, Tensor& count) override {
    struct {
      SplatCameraPush cam;
      uint32_t n, tiles_xy, off_means, off_covs, off_op, off_col, off_proj4, off_rect4, off_key, off_count, base;
    } push{splat_camera_push(op.camera), op.n, op.camera.tiles_x() | op.camera.tiles_y() << 16,  // <= 1024 each (check_camera)
           off(means), off(covs),
           off(opacity), off(colour), off4(proj, "splat_project: proj"), off4(rect, "splat_project: rect"), off(key),
           off(count), 0};
    static_assert(sizeof push <= 128);
    const std::shared_ptr<Buffer> b[] = {buffer(means), buffer(covs), buffer(opacity), buffer(colour),
                                         buffer(proj),  buffer(rect), buffer(key),     buffer(count)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_project", spec), b, push, op.n);
  }

  // Exclusive scan of n words (in[index[i]] when indexed) into out[0 … n]; chunks of 256 per invocation, the
  // chunk sums scanned recursively (integers: any order gives the same words).
  void scan_words(const std::shared_ptr<Buffer>& in, uint32_t off_in, const std::shared_ptr<Buffer>* index,
                  uint32_t off_index, uint32_t n, const std::shared_ptr<Buffer>& out, uint32_t off_out) {
    constexpr uint32_t kChunk = 256;
    if (n == 0) {
      rec_.fill(out, uint64_t(off_out) * 4, 4, 0);
      return;
    }
    const uint32_t parts = ceil_div(n, kChunk);
    auto partial = std::make_shared<Buffer>(dev_, uint64_t(parts) * 4 + 16);
    auto partial_scan = std::make_shared<Buffer>(dev_, uint64_t(parts + 1) * 4 + 16);
    struct {
      uint32_t n, chunk, off_in, off_index, off_out, indexed, base;
    } push{n, kChunk, off_in, off_index, off_out, index ? 1u : 0u, 0};
    const uint32_t spec0[] = {group_, 0}, spec1[] = {group_, 1};
    const std::shared_ptr<Buffer> b0[] = {in, index ? *index : nullptr, nullptr, partial};
    push.off_out = 0;
    dispatch_items(gpu::pipeline(dev_, "splat_scan", spec0), b0, push, parts);
    if (parts > 1)
      scan_words(partial, 0, nullptr, 0, parts, partial_scan, 0);
    else
      rec_.fill(partial_scan, 0, 8, 0);
    push.off_out = off_out;
    const std::shared_ptr<Buffer> b1[] = {in, index ? *index : nullptr, partial_scan, out};
    dispatch_items(gpu::pipeline(dev_, "splat_scan", spec1), b1, push, parts);
  }

  void run_splat_scan(const SplatScanOp& op, const Tensor& in, const Tensor* index, Tensor& out) override {
    const std::shared_ptr<Buffer> ix = index ? buffer(*index) : nullptr;
    scan_words(buffer(in), off(in), index ? &ix : nullptr, index ? off(*index) : 0, op.n, buffer(out), off(out));
  }

  // Stable LSD radix sort, 4-bit digits: per pass, digit counts per block of 256 (one invocation each), an
  // exclusive scan of the counts digit-major, then each block scatters its elements in order (ranks by scans).
  void run_splat_sort(const SplatSortOp& op, const Tensor& keys, const Tensor* values, Tensor& keys_out,
                      Tensor& values_out) override {
    constexpr uint32_t kBlock = 256;
    const uint32_t blocks = ceil_div(op.n, kBlock), passes = ceil_div(op.bits, 4);
    u32(uint64_t(blocks) * 16 + 1, "splat_sort counts");
    auto hist = std::make_shared<Buffer>(dev_, uint64_t(blocks) * 16 * 4 + 16);
    auto hist_scan = std::make_shared<Buffer>(dev_, (uint64_t(blocks) * 16 + 1) * 4 + 16);
    std::shared_ptr<Buffer> tk, tv;
    if (passes > 1) {
      tk = std::make_shared<Buffer>(dev_, uint64_t(op.n) * 4 + 16);
      tv = std::make_shared<Buffer>(dev_, uint64_t(op.n) * 4 + 16);
    }
    std::shared_ptr<Buffer> src_k = buffer(keys), src_v = values ? buffer(*values) : nullptr;
    uint32_t off_k = off(keys), off_v = values ? off(*values) : 0;
    const uint32_t spec[] = {group_};
    for (uint32_t pass = 0; pass < passes; ++pass) {
      const bool to_out = (passes - 1 - pass) % 2 == 0;
      std::shared_ptr<Buffer> dk = to_out ? buffer(keys_out) : tk, dv = to_out ? buffer(values_out) : tv;
      const uint32_t doff_k = to_out ? off(keys_out) : 0, doff_v = to_out ? off(values_out) : 0;
      struct {
        uint32_t n, blocks, shift, off_k, base;
      } cpush{op.n, blocks, 4 * pass, off_k, 0};
      const std::shared_ptr<Buffer> cb[] = {src_k, hist};
      dispatch_items(gpu::pipeline(dev_, "splat_sort_count", spec), cb, cpush, blocks);
      scan_words(hist, 0, nullptr, 0, blocks * 16, hist_scan, 0);
      struct {
        uint32_t n, blocks, shift, off_kin, off_vin, off_kout, off_vout, iota, base;
      } spush{op.n, blocks, 4 * pass, off_k, off_v, doff_k, doff_v, src_v ? 0u : 1u, 0};
      const std::shared_ptr<Buffer> sb[] = {src_k, src_v, hist_scan, dk, dv};
      dispatch_items(gpu::pipeline(dev_, "splat_sort_scatter", spec), sb, spush, blocks);
      src_k = dk, src_v = dv, off_k = doff_k, off_v = doff_v;
    }
  }

  void run_splat_expand(const SplatExpandOp& op, const Tensor& rect, const Tensor& order, const Tensor& offsets,
                        Tensor& tile, Tensor& gaussian) override {
    struct {
      uint32_t n, tiles_x, off_rect4, off_order, off_offsets, off_tile, off_gauss, base;
    } push{op.n, op.tiles_x, off4(rect, "splat_expand: rect"), off(order), off(offsets), off(tile), off(gaussian), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(rect), buffer(order), buffer(offsets), buffer(tile), buffer(gaussian)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_expand", spec), b, push, op.n);
  }

  void run_splat_tile_ranges(const SplatTileRangesOp& op, const Tensor& sorted_tile, const Tensor& sorted_value,
                             const Tensor& gaussian, Tensor& ranges, Tensor& sorted_gaussian, Tensor& slot_of) override {
    rec_.fill(buffer(ranges), ranges.offset() * 4, uint64_t(op.tiles) * 8, 0);
    if (op.intersections == 0) return;
    struct {
      uint32_t m, off_tile, off_value, off_gauss, off_ranges, off_sg, off_slot, base;
    } push{op.intersections, off(sorted_tile), off(sorted_value), off(gaussian), off(ranges), off(sorted_gaussian),
           off(slot_of), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(sorted_tile), buffer(sorted_value), buffer(gaussian),
                                         buffer(ranges),      buffer(sorted_gaussian), buffer(slot_of)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_tile_ranges", spec), b, push, op.intersections);
  }

  void check_tiles(const SplatRasterizeOp& op, const char* k) {
    if (op.tiles_x() > 65535 || op.tiles_y() > 65535) throw std::invalid_argument(std::string(k) + ": too many tiles");
  }

  // One workgroup of 16 per tile (a 16-pixel column each), front to back; a tile's list is walked in dispatches of kChunk
  // entries (limits.glsl), the state (C, T with its sign as the stop flag, last) carried in the outputs.
  void run_splat_rasterize(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                           const Tensor& sorted_gaussian, Tensor& image, Tensor& final_T, Tensor& last) override {
    check_tiles(op, "splat_rasterize");
    // Entries per dispatch: an entry costs 1 loop iteration, or 17 if the driver keeps the [[unroll]] loop over a
    // column's 16 pixels; a batch of 64 a few more.
    constexpr uint32_t kChunk = 2048;
    struct {
      uint32_t width, height, tiles_x, k0, k1, first, final;
      float bg_r, bg_g, bg_b;
      uint32_t off_image, off_T, off_last, off_proj4, off_ranges, off_sg;
    } push{op.width, op.height, op.tiles_x(), 0, 0, 1, 0, op.background[0], op.background[1], op.background[2],
           off(image), off(final_T), off(last), off4(proj, "splat_rasterize: proj"), off(ranges), off(sorted_gaussian)};
    const std::shared_ptr<Buffer> b[] = {buffer(proj), buffer(ranges), buffer(sorted_gaussian),
                                         buffer(image), buffer(final_T), buffer(last)};
    auto& pipe = gpu::pipeline(dev_, "splat_rasterize", {});
    const uint32_t chunks = std::max<uint32_t>(1, ceil_div(op.max_tile_len, kChunk));
    for (uint32_t c = 0; c < chunks; ++c) {
      push.k0 = c * kChunk, push.k1 = (c + 1) * kChunk, push.first = c == 0, push.final = c + 1 == chunks;
      rec_.dispatch(pipe, b, &push, sizeof push, op.tiles_x(), op.tiles_y());
    }
  }

  // One workgroup of 64 per tile (4 pixels each), back to front from the tile's largest `last`; each intersection's
  // gradient summed over the tile's pixels by a fixed tree in shared memory into its slot. Lists are walked in
  // dispatches of kChunk entries, the per-pixel state (T, the colour behind) carried in a scratch buffer.
  void run_splat_rasterize_backward(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                                    const Tensor& sorted_gaussian, const Tensor& final_T, const Tensor& last,
                                    const Tensor& d_image, Tensor& slots) override {
    check_tiles(op, "splat_rasterize_backward");
    constexpr uint32_t kChunk = 1024;
    rec_.fill(buffer(slots), slots.offset() * 4, uint64_t(op.intersections) * kSplatRecordFloats * 4, 0);
    auto state = std::make_shared<Buffer>(dev_, uint64_t(op.width) * op.height * 16 + 16);
    struct {
      uint32_t width, height, tiles_x, k0, k1, first;
      float bg_r, bg_g, bg_b;
      uint32_t off_T, off_last, off_d, off_proj4, off_ranges, off_sg, off_slots4;
    } push{op.width, op.height, op.tiles_x(), 0, 0, 1, op.background[0], op.background[1], op.background[2],
           off(final_T), off(last), off(d_image), off4(proj, "splat_rasterize_backward: proj"), off(ranges),
           off(sorted_gaussian), off4(slots, "splat_rasterize_backward: slots")};
    const std::shared_ptr<Buffer> b[] = {buffer(proj), buffer(ranges), buffer(sorted_gaussian), buffer(final_T),
                                         buffer(last), buffer(d_image), buffer(slots), state};
    auto& pipe = gpu::pipeline(dev_, "splat_rasterize_backward", {});
    const uint32_t chunks = std::max<uint32_t>(1, ceil_div(op.max_tile_len, kChunk));
    for (uint32_t c = 0; c < chunks; ++c) {
      push.k0 = c * kChunk, push.k1 = (c + 1) * kChunk, push.first = c == 0;
      rec_.dispatch(pipe, b, &push, sizeof push, op.tiles_x(), op.tiles_y());
    }
  }

  void run_splat_gather(const SplatGatherOp& op, const Tensor& order, const Tensor& offsets, const Tensor& slot_of,
                        const Tensor& slots, Tensor& grad) override {
    struct {
      uint32_t n, off_order, off_offsets, off_slot, off_slots4, off_grad4, base;
    } push{op.n, off(order), off(offsets), off(slot_of), off4(slots, "splat_gather: slots"), off4(grad, "splat_gather: grad"), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(order), buffer(offsets), buffer(slot_of), buffer(slots), buffer(grad)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_gather", spec), b, push, op.n);
  }

  void run_splat_project_backward(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& count,
                                  const Tensor& grad2d, Tensor& d_means, Tensor& d_covs, Tensor& d_opacity,
                                  Tensor& d_colour) override {
    struct {
      SplatCameraPush cam;
      uint32_t n, off_means, off_covs, off_count, off_g4, off_dm, off_dc, off_do, off_dcol, base;
    } push{splat_camera_push(op.camera), op.n, off(means), off(covs), off(count), off4(grad2d, "splat_project_backward: grad2d"),
           off(d_means), off(d_covs), off(d_opacity), off(d_colour), 0};
    static_assert(sizeof push <= 128);
    const std::shared_ptr<Buffer> b[] = {buffer(means), buffer(covs), buffer(count), buffer(grad2d),
                                         buffer(d_means), buffer(d_covs), buffer(d_opacity), buffer(d_colour)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_project_backward", spec), b, push, op.n);
  }

  void run_splat_sh_colour(const SplatShColourOp& op, const Tensor& means, const Tensor& base, const Tensor& sh1,
                           Tensor& colour) override {
    struct {
      float cx, cy, cz;
      uint32_t n, off_means, off_base, off_sh, off_col, base;
    } push{float(op.centre[0]), float(op.centre[1]), float(op.centre[2]), op.n, off(means), off(base), off(sh1),
           off(colour), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(means), buffer(base), buffer(sh1), buffer(colour)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_sh_colour", spec), b, push, op.n);
  }

  void run_splat_sh_colour_backward(const SplatShColourOp& op, const Tensor& means, const Tensor& base,
                                    const Tensor& sh1, const Tensor& d_colour, Tensor& d_base, Tensor& d_sh1,
                                    Tensor& d_means) override {
    struct {
      float cx, cy, cz;
      uint32_t n, off_means, off_base, off_sh, off_dcol, off_dbase, off_dsh, off_dm, base;
    } push{float(op.centre[0]), float(op.centre[1]), float(op.centre[2]), op.n, off(means), off(base), off(sh1),
           off(d_colour), off(d_base), off(d_sh1), off(d_means), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(means), buffer(base), buffer(sh1), buffer(d_colour),
                                         buffer(d_base), buffer(d_sh1), buffer(d_means)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_sh_colour_backward", spec), b, push, op.n);
  }

  // Densification's compaction: one invocation per flag entry (2n), each writing its row (a scatter by the scan's
  // offsets: no two entries share an output row, so no atomics).
  void run_splat_compact(const SplatCompactOp& op, const Tensor& src, const Tensor& flags, const Tensor& offsets,
                         const Tensor* delta, Tensor& dst) override {
    u32(uint64_t(op.n) * op.cols + src.offset(), "splat_compact src");
    u32(uint64_t(op.rows_out) * op.cols + dst.offset(), "splat_compact dst");
    struct {
      uint32_t n, cols, zero_children, has_delta, off_src, off_flags, off_offsets, off_delta, off_dst, base;
    } push{op.n, op.cols, op.zero_children ? 1u : 0u, delta ? 1u : 0u, off(src), off(flags), off(offsets),
           delta ? off(*delta) : 0u, off(dst), 0};
    const std::shared_ptr<Buffer> b[] = {buffer(src), buffer(flags), buffer(offsets), delta ? buffer(*delta) : nullptr, buffer(dst)};
    const uint32_t spec[] = {group_};
    dispatch_items(gpu::pipeline(dev_, "splat_compact", spec), b, push, 2ull * op.n);
  }

  // SSIM: the five maps of each channel blurred along rows then columns (splat_ssim_blur), the per-pixel SSIM, |x − y|
  // and the partials a, b, c (splat_ssim), their sums by reduce_cols (fixed order), the partials blurred again and
  // the gradient (splat_ssim_grad).
  void run_splat_ssim(const SplatSsimOp& op, const Tensor& image, const Tensor& target, Tensor& sums,
                      Tensor* d_image) override {
    const uint32_t np = u32(uint64_t(op.width) * op.height, "splat_ssim pixels");
    auto maps = std::make_shared<Buffer>(dev_, uint64_t(np) * 15 * 4 + 16);
    auto maps2 = std::make_shared<Buffer>(dev_, uint64_t(np) * 15 * 4 + 16);
    auto partial = std::make_shared<Buffer>(dev_, uint64_t(np) * 9 * 4 + 16);
    auto per_pixel = std::make_shared<Buffer>(dev_, uint64_t(np) * 2 * 4 + 16);
    struct {
      uint32_t width, height, off_x, off_y, off_out;
      float lam, inv_n;
      uint32_t base;
    } push{op.width, op.height, off(image), off(target), 0, op.l1_weight, float(1.0 / (3.0 * np)), 0};
    auto blur = [&](const std::shared_ptr<Buffer>& in, const std::shared_ptr<Buffer>& out, uint32_t mode,
                    uint32_t channels, uint32_t vertical) {
      const uint32_t spec[] = {group_, mode, channels, vertical};
      const std::shared_ptr<Buffer> b[] = {mode == 0 ? buffer(image) : in, buffer(target), out};
      // Four consecutive pixels of a line per invocation.
      const uint64_t items = vertical ? uint64_t(op.width) * ceil_div(op.height, 4) : uint64_t(ceil_div(op.width, 4)) * op.height;
      dispatch_items(gpu::pipeline(dev_, "splat_ssim_blur", spec), b, push, items);
    };
    blur(nullptr, maps, 0, 15, 0);
    blur(maps, maps2, 1, 15, 1);
    {
      const uint32_t spec[] = {group_};
      const std::shared_ptr<Buffer> b[] = {maps2, buffer(image), buffer(target), partial, per_pixel};
      dispatch_items(gpu::pipeline(dev_, "splat_ssim", spec), b, push, np);
    }
    reduce_cols(2, np, per_pixel, 0, buffer(sums), sums.offset());
    if (!d_image) return;
    blur(partial, maps, 1, 9, 0);
    blur(maps, maps2, 1, 9, 1);
    push.off_out = off(*d_image);
    const uint32_t spec[] = {group_};
    const std::shared_ptr<Buffer> b[] = {maps2, buffer(image), buffer(target), buffer(*d_image)};
    dispatch_items(gpu::pipeline(dev_, "splat_ssim_grad", spec), b, push, np);
  }

  void finish() override { rec_.submit_and_wait(); }

 protected:
  std::shared_ptr<detail::Storage> allocate(size_t n) override {
    auto s = std::make_shared<DeviceStorage>();
    // 16 bytes of padding: vec4 reads of an edge tile may pass the last element by up to 3 floats.
    if (n > (SIZE_MAX - 16) / sizeof(float)) throw GpuError("GPU: a tensor of " + std::to_string(n) + " floats has more bytes than size_t holds");
    s->buffer = std::make_shared<Buffer>(dev_, n * sizeof(float) + 16);
    return s;
  }

 private:
  static uint32_t off(const Tensor& t) { return u32(t.offset(), "tensor offset"); }

  // Workgroups along x a dispatch may have: the device's limit, at most 65535 (Vulkan's guaranteed minimum; the
  // kernels' 32-bit `base` arithmetic is written for it).
  uint32_t max_groups_x() const { return std::min<uint32_t>(dev_.info.max_workgroup_count[0], 65535); }

  // The one place dispatches are split at the workgroup-count limit: `items` invocations, `per_group` to a
  // workgroup along x (gy along y, the same in every dispatch), as few dispatches as the limit allows; each is told
  // where its items start through the push constant `first`.
  template <class Push>
  void dispatch_split(gpu::Pipeline& pipe, std::span<const std::shared_ptr<Buffer>> bindings, Push push,
                      uint32_t Push::*first, uint64_t items, uint32_t per_group = 0, uint32_t gy = 1) {
    if (per_group == 0) per_group = group_;
    const uint64_t per = uint64_t(max_groups_x()) * per_group;
    for (uint64_t i0 = 0; i0 < items; i0 += per) {
      push.*first = static_cast<uint32_t>(i0);
      rec_.dispatch(pipe, bindings, &push, sizeof push, ceil_div(std::min<uint64_t>(per, items - i0), per_group), gy);
    }
  }

  // One invocation per row (or element): the push constants' `row0`.
  template <class Push>
  void dispatch_rows(gpu::Pipeline& pipe, std::span<const std::shared_ptr<Buffer>> bindings, Push push, uint32_t rows) {
    dispatch_split(pipe, bindings, push, &Push::row0, rows);
  }

  // arap_local and arap_rhs: one invocation per (vertex, frame), the same bindings and push constants.
  void arap_pass(const char* kernel, const ArapOp& op, const Tensor& offset, const Tensor& table, const Tensor& in,
                 Tensor& out) {
    // Four frames per invocation when their records are vec4-aligned (U of arap_local, rhs of arap_rhs): one
    // ring-entry load and one loop iteration serve them all. Eight measured no faster (rat, B = 1024, loaded
    // VM: 80 against 84 frames per CPU-second). RATBODY_ARAP_FB overrides (tuning) where the records allow it.
    const Tensor& three = std::string(kernel) == "arap_local" ? in : out;
    uint32_t fb = three.offset() % 4 == 0 && op.frames % 4 == 0 ? 4 : 1;
    if (arap_fb_knob_ && fb > 1 && op.frames % *arap_fb_knob_ == 0) fb = *arap_fb_knob_;
    const uint32_t spec[] = {group_, fb};
    auto& pipe = gpu::pipeline(dev_, kernel, spec);
    struct {
      uint32_t n, frames, off_offset, off_table4, off_in, off_out, base;
    } push{op.n, op.frames, off(offset), off(table) / 4, off(in), off(out), 0};
    const std::shared_ptr<Buffer> bindings[] = {buffer(offset), buffer(table), buffer(in), buffer(out)};
    u32(uint64_t(op.n) * op.frames * 12, "arap records");
    dispatch_split(pipe, bindings, push, &decltype(push)::base, uint64_t(op.n) * op.frames / fb);
  }

  // The vec4 path of gemm.comp reads A and B four floats at a time (see the shader).
  bool vec4_ok(const GemmOp& r, uint64_t off_a, uint64_t off_b) const {
    auto m4 = [](uint64_t v) { return v % 4 == 0; };
    return m4(r.K) && m4(r.lda) && m4(r.ldb) && m4(off_a) && m4(off_b) && m4(r.stride_a) &&
           m4(r.stride_b) && (!r.trans_a || tile_.tm % 4 == 0);
  }

  static const std::shared_ptr<Buffer>& buffer(const Tensor& t) {
    return static_cast<DeviceStorage*>(t.storage())->buffer;
  }

  // The chunk of rows summed by one invocation: a function of the shape only (reproducibility).
  static uint32_t row_chunk(uint32_t rows) { return std::max<uint32_t>(64, ceil_div(rows, 65535)); }

  void reduce_rows(uint32_t rows, uint32_t cols, const std::shared_ptr<Buffer>& x, size_t off_x,
                   const std::shared_ptr<Buffer>& y, size_t off_y) {
    const bool vec4 = cols % 4 == 0 && off_x % 4 == 0 && off_y % 4 == 0;
    const uint32_t spec[] = {group_, vec4};
    auto& pipe = gpu::pipeline(dev_, "reduce_rows", spec);
    const uint32_t chunk = row_chunk(rows), nchunks = ceil_div(rows, chunk);
    const uint32_t gx = ceil_div(vec4 ? cols / 4 : cols, group_);
    struct {
      uint32_t rows, cols, off_x, off_y, chunk;
    } push{rows, cols, u32(off_x, "offset"), u32(off_y, "offset"), chunk};
    if (nchunks == 1) {
      const std::shared_ptr<Buffer> bindings[] = {x, y};
      rec_.dispatch(pipe, bindings, &push, sizeof push, gx, 1);
      return;
    }
    auto partial = std::make_shared<Buffer>(dev_, uint64_t(nchunks) * cols * sizeof(float) + 16);
    push.off_y = 0;
    const std::shared_ptr<Buffer> pass1[] = {x, partial};
    rec_.dispatch(pipe, pass1, &push, sizeof push, gx, nchunks);
    reduce_rows(nchunks, cols, partial, 0, y, off_y);
  }

  void reduce_cols(uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) {
    reduce_cols(rows, cols, buffer(x), x.offset(), buffer(y), y.offset());
  }

  // Rows longer than one invocation may loop (limits.glsl) are summed in chunks, then the chunks.
  void reduce_cols(uint32_t rows, uint32_t cols, const std::shared_ptr<Buffer>& x, size_t off_x,
                   const std::shared_ptr<Buffer>& y, size_t off_y) {
    const bool vec4 = cols % 4 == 0 && off_x % 4 == 0;
    const uint32_t chunk = vec4 ? 4 * kMaxLoopIterations : kMaxLoopIterations;
    const uint32_t nchunks = ceil_div(cols, chunk);
    const uint32_t spec[] = {group_, vec4};
    auto& pipe = gpu::pipeline(dev_, "reduce_cols", spec);
    std::shared_ptr<Buffer> out = y;
    if (nchunks > 1) out = std::make_shared<Buffer>(dev_, uint64_t(rows) * nchunks * sizeof(float) + 16);
    struct {
      uint32_t rows, cols, off_x, off_y, row0, chunk;
    } push{rows, cols, u32(off_x, "offset"), nchunks > 1 ? 0 : u32(off_y, "offset"), 0, chunk};
    const std::shared_ptr<Buffer> bindings[] = {x, out};
    dispatch_split(pipe, bindings, push, &decltype(push)::row0, rows, group_, nchunks);
    if (nchunks > 1) reduce_cols(rows, nchunks, out, 0, y, off_y);
  }

  std::shared_ptr<gpu::Context> ctx_;
  std::optional<uint32_t> arap_fb_knob_, subst_tc_knob_;
  gpu::detail::Device& dev_;
  gpu::Recorder rec_;
  GemmTile tile_;
  bool share_a_ok_ = false;
  uint32_t group_;
};

}  // namespace

std::unique_ptr<Backend> make_vk_backend(std::shared_ptr<gpu::Context> context) {
  return std::make_unique<VkBackend>(std::move(context));
}

}  // namespace ratbody
