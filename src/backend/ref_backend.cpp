// The `ref` backend: host memory and the plain references of kernels_ref/.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "kernels_ref/adamw.hpp"
#include "kernels_ref/arap_local.hpp"
#include "kernels_ref/arap_rhs.hpp"
#include "kernels_ref/arap_subst.hpp"
#include "kernels_ref/elementwise.hpp"
#include "kernels_ref/layernorm.hpp"
#include "kernels_ref/point_l2.hpp"
#include "kernels_ref/position_consistency.hpp"
#include "kernels_ref/positional_encoding.hpp"
#include "kernels_ref/silhouette_loss.hpp"
#include "kernels_ref/softmax.hpp"
#include "kernels_ref/splat_compact.hpp"
#include "kernels_ref/splat_project.hpp"
#include "kernels_ref/splat_rasterize.hpp"
#include "kernels_ref/splat_sh.hpp"
#include "kernels_ref/splat_sort.hpp"
#include "kernels_ref/splat_ssim.hpp"
#include "kernels_ref/gemm.hpp"
#include "kernels_ref/reduce.hpp"
#include "ratbody/backend.hpp"

namespace ratbody {
namespace {

// Freed large host buffers, kept by size for the next allocation of the same size: the network allocates
// the same tensors every pass, and the fresh pages of a large allocation cost a page fault each (a tenth of
// an inference pass at 64 frames). At most kIdleBytes wait here; the rest is freed.
class BufferCache {
 public:
  static constexpr size_t kMinFloats = size_t(1) << 16, kIdleBytes = size_t(1) << 30;

  static BufferCache& get() {
    static BufferCache* c = new BufferCache;  // never destroyed: storages may outlive static destructors
    return *c;
  }
  std::unique_ptr<float[]> take(size_t n) {
    if (n >= kMinFloats) {
      std::lock_guard lock(m_);
      if (auto it = free_.find(n); it != free_.end()) {
        std::unique_ptr<float[]> p = std::move(it->second);
        free_.erase(it);
        idle_ -= n * sizeof(float);
        return p;
      }
    }
    return std::unique_ptr<float[]>(new float[n]);  // uninitialised, as Backend::tensor(n) promises
  }
  void give(std::unique_ptr<float[]> p, size_t n) {
    if (n < kMinFloats) return;
    std::lock_guard lock(m_);
    if (idle_ + n * sizeof(float) > kIdleBytes) return;
    idle_ += n * sizeof(float);
    free_.emplace(n, std::move(p));
  }

 private:
  std::mutex m_;
  std::unordered_multimap<size_t, std::unique_ptr<float[]>> free_;
  size_t idle_ = 0;
};

struct HostStorage : detail::Storage {
  explicit HostStorage(size_t n) : data(BufferCache::get().take(n)) {}
  ~HostStorage() override { BufferCache::get().give(std::move(data), size); }
  std::unique_ptr<float[]> data;
};

// RATBODY_PROFILE set and not "0" (as the vk backend's GPU profiler reads it, src/gpu/context.cpp): wall time per
// operation (gemm per shape), printed to stderr when the backend goes.
bool profile_requested() {
  const char* v = std::getenv("RATBODY_PROFILE");
  return v && *v && std::string(v) != "0";
}

class Profile {
 public:
  Profile() : on_(profile_requested()) {}
  ~Profile() {
    if (!on_ || rows_.empty()) return;
    std::vector<std::pair<double, std::string>> v;
    double total = 0;
    for (auto& [k, t] : rows_) v.push_back({t.first, k + " x" + std::to_string(t.second)}), total += t.first;
    std::sort(v.rbegin(), v.rend());
    std::fprintf(stderr, "ref profile: %.1f ms in operations\n", total * 1e3);
    for (auto& [t, k] : v) std::fprintf(stderr, "  %8.1f ms %5.1f%%  %s\n", t * 1e3, 100 * t / total, k.c_str());
  }
  bool on() const { return on_; }
  void add(const std::string& key, double seconds) {
    auto& r = rows_[key];
    r.first += seconds;
    ++r.second;
  }

 private:
  bool on_;
  std::map<std::string, std::pair<double, long>> rows_;
};

class RefBackend final : public Backend {
 public:
  std::string name() const override { return "ref"; }

  // Times the rest of the enclosing scope under `key` when profiling.
  struct Timed {
    Profile& p;
    std::string key;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    ~Timed() {
      if (p.on()) p.add(key, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  };
  Timed timed(const char* op) { return {profile_, profile_.on() ? op : ""}; }

  void run_write(Tensor& t, std::span<const float> v) override {
    std::copy(v.begin(), v.end(), span(t).begin());
  }
  void run_read(const Tensor& t, std::span<float> v) override {
    auto s = span(t);
    std::copy(s.begin(), s.end(), v.begin());
  }
  void run_fill(Tensor& t, float value) override {
    const Timed timer = timed("fill");
    auto s = span(t);
    std::fill(s.begin(), s.end(), value);
  }
  void run_copy(const Tensor& src, Tensor& dst) override {
    const Timed timer = timed("copy");
    std::memmove(span(dst).data(), span(src).data(), src.size() * sizeof(float));
  }
  void run_gemm(const GemmOp& op, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias) override {
    Timed t{profile_, profile_.on() ? "gemm " + std::to_string(op.M) + "x" + std::to_string(op.N) + "x" +
                                          std::to_string(op.K) + (op.trans_a ? " At" : "") + (op.trans_b ? " Bt" : "") +
                                          " batch " + std::to_string(op.batch)
                                    : ""};
    ref::gemm(op, span(a), span(b), span(c), bias ? span(*bias) : std::span<float>{});
  }
  void run_elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha) override {
    const Timed timer = timed(op == EwOp::gelu ? "gelu" : op == EwOp::gelu_bwd ? "gelu_bwd" : "elementwise");
    ref::elementwise(op, span(a), b ? span(*b) : std::span<float>{}, span(y), alpha);
  }
  void run_reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) override {
    const Timed timer = timed("reduce_sum");
    if (axis == ReduceAxis::rows)
      ref::reduce_rows(rows, cols, span(x), span(y));
    else
      ref::reduce_cols(rows, cols, span(x), span(y));
  }
  void run_layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta, Tensor& y,
                 Tensor& mean, Tensor& rstd) override {
    const Timed timer = timed("layernorm");
    ref::layernorm<float>(op.rows, op.cols, op.eps, span(x), span(gamma), span(beta), span(y), span(mean), span(rstd));
  }
  void run_layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& mean,
                          const Tensor& rstd, const Tensor& dy, Tensor& dx, Tensor& dgamma, Tensor& dbeta) override {
    const Timed timer = timed("layernorm_backward");
    ref::layernorm_backward<float>(op.rows, op.cols, span(x), span(gamma), span(mean), span(rstd), span(dy), span(dx),
                                   span(dgamma), span(dbeta));
  }
  void run_softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y) override {
    const Timed timer = timed("softmax");
    ref::softmax<float>(op.rows, op.cols, op.scale, op.rows_per_mask, span(x), keep ? span(*keep) : std::span<float>{}, span(y));
  }
  void run_softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx) override {
    const Timed timer = timed("softmax_backward");
    ref::softmax_backward<float>(op.rows, op.cols, op.scale, span(y), span(dy), span(dx));
  }
  void run_adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v) override {
    const Timed timer = timed("adamw");
    ref::adamw(op, span(param), span(grad), span(m), span(v));
  }

  void run_point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask, Tensor& dist,
                Tensor& grad) override {
    ref::point_l2<float>(op.n, op.scale, span(pred), span(target), span(mask), span(dist), span(grad));
  }

  void run_position_consistency(const PositionConsistencyOp& op, const PositionConsistencyTensors& t, const Tensor& x,
                                Tensor& dist, Tensor& grad) override {
    const std::vector<uint32_t> nb = words(t.neighbours), offset = words(t.user_offset), users = words(t.users);
    // Indices are checked here (the device trusts them): a bad one would read out of bounds.
    for (uint32_t v : nb)
      if (v >= op.n) throw std::invalid_argument("position_consistency: a neighbour index is out of range");
    for (uint32_t i = 0; i < op.n; ++i)
      if (offset[i] > offset[i + 1] || offset[i + 1] > users.size())
        throw std::invalid_argument("position_consistency: user_offset is not ascending within users");
    for (uint32_t u : users)
      if (u >= 4 * op.n) throw std::invalid_argument("position_consistency: a user index is out of range");
    std::vector<float> terms(size_t(op.frames) * op.n * 16);
    ref::position_consistency_terms<float>(op.frames, op.n, nb.data(), span(t.coef).data(), span(x).data(), op.scale,
                                           span(dist).data(), terms.data());
    ref::position_consistency_gather<float>(op.frames, op.n, offset.data(), users.data(), terms.data(), span(grad).data());
  }

  void run_silhouette_loss(const SilhouetteLossOp& op, const Tensor& cameras, const Tensor& dt, const Tensor& x,
                           Tensor& loss, Tensor& grad) override {
    const float* c = span(cameras).data();
    // The records are checked here (the device trusts them): a bad size or offset would read out of bounds.
    for (size_t r = 0; r < size_t(op.frames) * op.views; ++r) {
      const float* rec = c + r * kSilhouetteCameraFloats;
      const uint64_t W = ref::silhouette_word(rec + 22), H = ref::silhouette_word(rec + 23), o = ref::silhouette_word(rec + 24);
      if (W == 0) continue;
      if (W < 2 || H < 2 || o + W * H > dt.size())
        throw std::invalid_argument("silhouette_loss: camera record " + std::to_string(r) + " (frame " +
                                    std::to_string(r / op.views) + ", view " + std::to_string(r % op.views) + "): a " +
                                    std::to_string(W) + "x" + std::to_string(H) + " image at " + std::to_string(o) +
                                    " does not fit in dt (" + std::to_string(dt.size()) + " floats; at least 2x2)");
    }
    std::vector<float> sums(size_t(op.frames) * op.n * 2);
    ref::silhouette_point_sums<float>(op.frames, op.n, op.views, c, span(dt).data(), span(x).data(), sums.data(),
                                      span(grad).data());
    ref::silhouette_frame_sums<float>(op.frames, op.n, sums.data(), span(loss).data(), span(grad).data());
  }

  void run_positional_encoding(const PositionalEncodingOp& op, const Tensor& coords, Tensor& dst) override {
    ref::positional_encoding(op, span(coords).data(), span(dst).data());
  }

  void run_arap_local(const ArapOp& op, const ArapRingTensors& ring, const Tensor& U, Tensor& R) override {
    const std::vector<uint32_t> offset = ring_offsets(op, ring, ring.local, "arap_local");
    ref::arap_local_ring(int(op.n), int(op.frames), offset.data(), span(ring.local).data(), span(U).data(),
                         span(R).data(), {1, op.frames});
  }
  void run_arap_rhs(const ArapOp& op, const ArapRingTensors& ring, const Tensor& R, Tensor& rhs) override {
    const std::vector<uint32_t> offset = ring_offsets(op, ring, ring.rhs, "arap_rhs");
    ref::arap_rhs_ring(int(op.n), int(op.frames), offset.data(), span(ring.rhs).data(), span(R).data(),
                       span(rhs).data(), {1, op.frames});
  }
  void run_arap_subst(const ArapSubstOp& op, const Tensor& rows, const Tensor& entries, const Tensor& b,
                      Tensor& x) override {
    const std::vector<uint32_t> bw = words(rows), ew = words(entries);
    // Indices are checked here (the device trusts them; ArapSubstOp): a bad one would read out of bounds.
    const size_t count = ew.size() / ref::kSubstEntryWords;
    uint32_t prev = 0;
    for (uint32_t q = 0; q < op.blocks; ++q) {
      const uint32_t* w = bw.data() + size_t(ref::kSubstBlockWords) * q;
      bool ok = w[0] >= prev && w[0] <= count && w[1] >= 1 && w[1] <= ref::kSubstBlock;
      for (uint32_t i = 0; ok && i < w[1]; ++i) ok = w[4 + i] < op.b_rows && w[8 + i] < op.x_rows;
      if (!ok) throw std::invalid_argument("arap_subst: block " + std::to_string(q) + " has an index out of range");
      prev = w[0];
    }
    if (prev != count) throw std::invalid_argument("arap_subst: the last block must end at the last entry");
    for (size_t e = 0; e < count; ++e)
      if (ew[ref::kSubstEntryWords * e + 4] >= op.x_rows) throw std::invalid_argument("arap_subst: an entry's column is out of range");
    ref::arap_subst(op.blocks, op.k, bw.data(), ew.data(), span(b).data(), span(x).data());
  }

  // ---- GaussianRat's rasteriser: the double references of kernels_ref/splat_*.hpp ----
  void run_splat_project(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& opacity,
                         const Tensor& colour, Tensor& proj, Tensor& rect, Tensor& key, Tensor& count) override {
    const Timed timer = timed("splat_project");
    std::vector<uint32_t> r(4 * size_t(op.n)), k(op.n), c(op.n);
    ref::splat_project<float>(op, span(means).data(), span(covs).data(), span(opacity).data(), span(colour).data(),
                              span(proj).data(), r.data(), k.data(), c.data());
    put(rect, r), put(key, k), put(count, c);
  }
  void run_splat_scan(const SplatScanOp& op, const Tensor& in, const Tensor* index, Tensor& out) override {
    const Timed timer = timed("splat_scan");
    const std::vector<uint32_t> w = words(in), ix = index ? words(*index) : std::vector<uint32_t>{};
    if (index)
      for (uint32_t i = 0; i < op.n; ++i)
        if (ix[i] >= w.size()) throw std::invalid_argument("splat_scan: index " + std::to_string(ix[i]) + " is past in");
    std::vector<uint32_t> o(size_t(op.n) + 1);
    ref::splat_scan(op, w.data(), index ? ix.data() : nullptr, o.data());
    put(out, o);
  }
  void run_splat_sort(const SplatSortOp& op, const Tensor& keys, const Tensor* values, Tensor& keys_out,
                      Tensor& values_out) override {
    const Timed timer = timed("splat_sort");
    const std::vector<uint32_t> k = words(keys), v = values ? words(*values) : std::vector<uint32_t>{};
    std::vector<uint32_t> ko(op.n), vo(op.n);
    ref::splat_sort(op, k.data(), values ? v.data() : nullptr, ko.data(), vo.data());
    put(keys_out, ko), put(values_out, vo);
  }
  void run_splat_expand(const SplatExpandOp& op, const Tensor& rect, const Tensor& order, const Tensor& offsets,
                        Tensor& tile, Tensor& gaussian) override {
    const Timed timer = timed("splat_expand");
    const std::vector<uint32_t> r = words(rect), o = words(order), off = words(offsets);
    for (uint32_t p = 0; p < op.n; ++p) {
      if (o[p] >= op.n) throw std::invalid_argument("splat_expand: order holds an id >= n");
      const uint32_t* b = r.data() + 4 * size_t(o[p]);
      if (b[2] < b[0] || b[3] < b[1] || b[2] > op.tiles_x || off[p + 1] < off[p] || off[p + 1] > op.intersections ||
          uint64_t(b[2] - b[0]) * (b[3] - b[1]) != off[p + 1] - off[p])
        throw std::invalid_argument("splat_expand: rect and offsets disagree for Gaussian " + std::to_string(o[p]));
    }
    std::vector<uint32_t> t(op.intersections), g(op.intersections);
    ref::splat_expand(op, r.data(), o.data(), off.data(), t.data(), g.data());
    put(tile, t), put(gaussian, g);
  }
  void run_splat_tile_ranges(const SplatTileRangesOp& op, const Tensor& sorted_tile, const Tensor& sorted_value,
                             const Tensor& gaussian, Tensor& ranges, Tensor& sorted_gaussian, Tensor& slot_of) override {
    const Timed timer = timed("splat_tile_ranges");
    const std::vector<uint32_t> t = words(sorted_tile), v = words(sorted_value), g = words(gaussian);
    for (uint32_t s = 0; s < op.intersections; ++s)
      if (t[s] >= op.tiles || v[s] >= op.intersections || (s && t[s] < t[s - 1]))
        throw std::invalid_argument("splat_tile_ranges: sorted_tile must be ascending tiles, sorted_value < intersections");
    std::vector<uint32_t> r(2 * size_t(op.tiles)), sg(op.intersections), so(op.intersections);
    ref::splat_tile_ranges(op, t.data(), v.data(), g.data(), r.data(), sg.data(), so.data());
    put(ranges, r), put(sorted_gaussian, sg), put(slot_of, so);
  }
  void check_lists(const char* k, const SplatRasterizeOp& op, const Tensor& proj, const std::vector<uint32_t>& r,
                   const std::vector<uint32_t>& sg) {
    const size_t n = proj.size() / kSplatRecordFloats, tiles = size_t(op.tiles_x()) * op.tiles_y();
    for (size_t t = 0; t < tiles; ++t)
      if (r[2 * t] > r[2 * t + 1] || r[2 * t + 1] > op.intersections)
        throw std::invalid_argument(std::string(k) + ": tile " + std::to_string(t) + "'s range is out of order or past the list");
    for (uint32_t s = 0; s < op.intersections; ++s)
      if (sg[s] >= n) throw std::invalid_argument(std::string(k) + ": sorted_gaussian names a Gaussian past proj");
  }
  void run_splat_rasterize(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                           const Tensor& sorted_gaussian, Tensor& image, Tensor& final_T, Tensor& last) override {
    const Timed timer = timed("splat_rasterize");
    const std::vector<uint32_t> r = words(ranges), sg = words(sorted_gaussian);
    check_lists("splat_rasterize", op, proj, r, sg);
    std::vector<uint32_t> l(size_t(op.width) * op.height);
    ref::splat_rasterize<float>(op, span(proj).data(), r.data(), sg.data(), span(image).data(), span(final_T).data(), l.data());
    put(last, l);
  }
  void run_splat_rasterize_backward(const SplatRasterizeOp& op, const Tensor& proj, const Tensor& ranges,
                                    const Tensor& sorted_gaussian, const Tensor& final_T, const Tensor& last,
                                    const Tensor& d_image, Tensor& slots) override {
    const Timed timer = timed("splat_rasterize_backward");
    const std::vector<uint32_t> r = words(ranges), sg = words(sorted_gaussian), l = words(last);
    check_lists("splat_rasterize_backward", op, proj, r, sg);
    for (uint32_t py = 0; py < op.height; ++py)
      for (uint32_t px = 0; px < op.width; ++px) {
        const uint32_t t = (py / kSplatTile) * op.tiles_x() + px / kSplatTile, q = l[size_t(py) * op.width + px];
        if (q != 0 && (q <= r[2 * t] || q > r[2 * t + 1]))
          throw std::invalid_argument("splat_rasterize_backward: last names an intersection outside the pixel's tile");
      }
    ref::splat_rasterize_backward<float>(op, span(proj).data(), r.data(), sg.data(), span(final_T).data(), l.data(),
                                         span(d_image).data(), span(slots).data());
  }
  void run_splat_gather(const SplatGatherOp& op, const Tensor& order, const Tensor& offsets, const Tensor& slot_of,
                        const Tensor& slots, Tensor& grad) override {
    const Timed timer = timed("splat_gather");
    const std::vector<uint32_t> o = words(order), off = words(offsets), so = words(slot_of);
    for (uint32_t p = 0; p < op.n; ++p)
      if (o[p] >= op.n || off[p + 1] < off[p] || off[p + 1] > op.intersections)
        throw std::invalid_argument("splat_gather: order or offsets out of range");
    for (uint32_t e = 0; e < op.intersections; ++e)
      if (so[e] >= op.intersections) throw std::invalid_argument("splat_gather: slot_of out of range");
    ref::splat_gather<float>(op, o.data(), off.data(), so.data(), span(slots).data(), span(grad).data());
  }
  void run_splat_project_backward(const SplatProjectOp& op, const Tensor& means, const Tensor& covs, const Tensor& count,
                                  const Tensor& grad2d, Tensor& d_means, Tensor& d_covs, Tensor& d_opacity,
                                  Tensor& d_colour) override {
    const Timed timer = timed("splat_project_backward");
    const std::vector<uint32_t> c = words(count);
    ref::splat_project_backward<float>(op, span(means).data(), span(covs).data(), c.data(), span(grad2d).data(),
                                       span(d_means).data(), span(d_covs).data(), span(d_opacity).data(),
                                       span(d_colour).data());
  }
  void run_splat_sh_colour(const SplatShColourOp& op, const Tensor& means, const Tensor& base, const Tensor& sh1,
                           Tensor& colour) override {
    const Timed timer = timed("splat_sh_colour");
    ref::splat_sh_colour<float>(op, span(means).data(), span(base).data(), span(sh1).data(), span(colour).data());
  }
  void run_splat_sh_colour_backward(const SplatShColourOp& op, const Tensor& means, const Tensor& base,
                                    const Tensor& sh1, const Tensor& d_colour, Tensor& d_base, Tensor& d_sh1,
                                    Tensor& d_means) override {
    const Timed timer = timed("splat_sh_colour_backward");
    ref::splat_sh_colour_backward<float>(op, span(means).data(), span(base).data(), span(sh1).data(),
                                         span(d_colour).data(), span(d_base).data(), span(d_sh1).data(),
                                         span(d_means).data());
  }
  // The flags and their scan are checked (0 or 1 each; offsets their exclusive scan, ending at rows_out): the
  // device trusts them.
  void run_splat_compact(const SplatCompactOp& op, const Tensor& src, const Tensor& flags, const Tensor& offsets,
                         const Tensor* delta, Tensor& dst) override {
    const Timed timer = timed("splat_compact");
    const std::vector<uint32_t> f = words(flags), o = words(offsets);
    const uint64_t entries = 2ull * op.n;
    if (o[0] != 0) throw std::invalid_argument("splat_compact: offsets[0] is not 0");
    for (uint64_t j = 0; j < entries; ++j) {
      if (f[j] > 1) throw std::invalid_argument("splat_compact: flag " + std::to_string(j) + " is neither 0 nor 1");
      if (o[j + 1] != o[j] + f[j])
        throw std::invalid_argument("splat_compact: offsets are not the exclusive scan of the flags at " + std::to_string(j));
    }
    if (o[entries] != op.rows_out)
      throw std::invalid_argument("splat_compact: the flags give " + std::to_string(o[entries]) + " rows, rows_out is " +
                                  std::to_string(op.rows_out));
    ref::splat_compact<float>(op, span(src).data(), f.data(), o.data(), delta ? span(*delta).data() : nullptr,
                              span(dst).data());
  }
  void run_splat_ssim(const SplatSsimOp& op, const Tensor& image, const Tensor& target, Tensor& sums,
                      Tensor* d_image) override {
    const Timed timer = timed("splat_ssim");
    ref::splat_ssim<float>(op, span(image).data(), span(target).data(), span(sums).data(),
                           d_image ? span(*d_image).data() : nullptr);
  }

  void finish() override {}

 protected:
  std::shared_ptr<detail::Storage> allocate(size_t n) override {
    auto s = std::make_shared<HostStorage>(n);
    s->size = n;
    return s;
  }

 private:
  Profile profile_;

  // 32-bit words stored by their bits in a float tensor, copied out (no aliasing of float storage as int).
  static void put(Tensor& t, const std::vector<uint32_t>& w) {
    std::memcpy(span(t).data(), w.data(), std::min(w.size(), t.size()) * sizeof(float));
  }
  static std::vector<uint32_t> words(const Tensor& t) {
    std::vector<uint32_t> w(t.size());
    std::memcpy(w.data(), span(t).data(), t.size() * sizeof(float));
    return w;
  }

  // The ring offsets, checked against the table (entries in range, vertices < n): the device trusts them.
  static std::vector<uint32_t> ring_offsets(const ArapOp& op, const ArapRingTensors& ring, const Tensor& table,
                                            const char* name) {
    std::vector<uint32_t> offset = words(ring.offset);
    const std::vector<uint32_t> t = words(table);
    for (uint32_t k = 0; k < op.n; ++k)
      if (offset[k] > offset[k + 1] || offset[k + 1] > t.size() / 4)
        throw std::invalid_argument(std::string(name) + ": ring offsets out of order or past the table");
    for (uint32_t e = offset[0]; e < offset[op.n]; ++e)
      if (t[4 * e + 3] >= op.n) throw std::invalid_argument(std::string(name) + ": ring entry names a vertex >= n");
    return offset;
  }

  static std::span<float> span(const Tensor& t) {
    auto* s = static_cast<HostStorage*>(t.storage());
    return std::span<float>(s->data.get() + t.offset(), t.size());
  }
};

}  // namespace

std::unique_ptr<Backend> make_ref_backend() { return std::make_unique<RefBackend>(); }

}  // namespace ratbody
