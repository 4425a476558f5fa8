#include "ratbody/check.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "kernels_ref/arap_subst.hpp"
#include "kernels_ref/arap_topology.hpp"
#include "kernels_ref/position_consistency.hpp"
#include "kernels_ref/silhouette_loss.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody {

double normalised_error(std::span<const float> a, std::span<const float> b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double num = 0, den = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) || std::isnan(b[i])) return std::numeric_limits<double>::infinity();
    const double d = double(a[i]) - double(b[i]);
    num += d * d;
    den += double(b[i]) * b[i];
  }
  if (den == 0) return num == 0 ? 0 : std::numeric_limits<double>::infinity();
  return num / den;
}

namespace {
// Index words carried by their bits in a float tensor (Backend::tensor_u32's layout), for KernelCase inputs.
std::vector<float> word_floats(const std::vector<uint32_t>& w) {
  std::vector<float> f(w.size());
  std::memcpy(f.data(), w.data(), w.size() * sizeof(float));
  return f;
}
}  // namespace

std::vector<float> random_vector(size_t n, uint64_t seed, float lo, float hi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = u(rng);
  return v;
}

std::vector<float> run_case(Backend& be, const KernelCase& kc) {
  std::vector<Tensor> in;
  for (const auto& v : kc.inputs) in.push_back(be.tensor(v));
  Tensor out = be.tensor(kc.output_size);
  if (kc.output_init.empty())
    be.fill(out, std::numeric_limits<float>::quiet_NaN());  // anything left unwritten shows up as NaN
  else
    be.write(out, kc.output_init);
  kc.run(be, in, out);
  return be.read(out);
}

namespace {

// The self-check cases of GEMM.
void add_gemm_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  // GEMM: a tile-multiple shape, odd shapes, both transposes, a batch with beta and bias.
  struct G {
    uint32_t M, N, K, batch;
    bool ta, tb, bias;
    float beta;
  };
  const G gemms[] = {{64, 64, 32, 1, false, false, false, 0.0f},
                     {37, 53, 19, 1, false, false, true, 0.0f},
                     {33, 17, 65, 3, true, false, false, 0.5f},
                     {9, 130, 7, 2, false, true, true, -1.0f},
                     {5, 3, 11, 1, true, true, false, 0.0f}};
  for (const G& g : gemms) {
    GemmOp op{.M = g.M, .N = g.N, .K = g.K, .trans_a = g.ta, .trans_b = g.tb, .alpha = 0.75f, .beta = g.beta, .batch = g.batch};
    GemmOp r = op.resolved();
    KernelCase kc;
    kc.inputs = {random_vector(r.extent_a(), seed + 1), random_vector(r.extent_b(), seed + 2),
                 random_vector(g.N, seed + 3)};
    kc.output_size = r.extent_c();
    if (g.beta != 0.0f) kc.output_init = random_vector(r.extent_c(), seed + 4);
    bool bias = g.bias;
    kc.run = [op, bias](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      be.gemm(op, in[0], in[1], out, bias ? &in[2] : nullptr);
    };
    std::string shape = std::to_string(g.M) + "x" + std::to_string(g.N) + "x" + std::to_string(g.K) +
                        (g.batch > 1 ? " b" + std::to_string(g.batch) : "") + (g.ta ? " At" : "") +
                        (g.tb ? " Bt" : "") + (g.bias ? " +bias" : "") + (g.beta != 0 ? " beta" : "");
    cases.push_back({"gemm", shape, 1e-10, std::move(kc)});
  }
}

// The self-check cases of element-wise ops.
void add_elementwise_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  // Element-wise: every op at a length that is not a multiple of the workgroup.
  for (EwOp op : {EwOp::add, EwOp::mul, EwOp::scale, EwOp::relu, EwOp::relu_bwd, EwOp::gelu, EwOp::gelu_bwd}) {
    KernelCase kc;
    const size_t n = 1000 + 3;
    kc.inputs = {random_vector(n, seed + 10, -4.0f, 4.0f), random_vector(n, seed + 11)};
    kc.output_size = n;
    kc.run = [op](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      be.elementwise(op, in[0], is_binary(op) ? &in[1] : nullptr, out, 0.5f);
    };
    cases.push_back({"elementwise", to_string(op) + " n=1003", 1e-10, std::move(kc)});
  }
}

// The self-check cases of the reductions.
void add_reduce_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  // Reductions: a shape with one chunk and one with several (two passes).
  for (auto [rows, cols] : {std::pair<uint32_t, uint32_t>{7, 5}, {1000, 37}, {3, 1000}}) {
    for (ReduceAxis axis : {ReduceAxis::rows, ReduceAxis::cols}) {
      KernelCase kc;
      kc.inputs = {random_vector(size_t(rows) * cols, seed + 20)};
      kc.output_size = axis == ReduceAxis::rows ? cols : rows;
      kc.run = [axis, rows, cols](Backend& be, std::vector<Tensor>& in, Tensor& out) {
        be.reduce_sum(axis, rows, cols, in[0], out);
      };
      cases.push_back({axis == ReduceAxis::rows ? "reduce_rows" : "reduce_cols",
                       std::to_string(rows) + "x" + std::to_string(cols), 1e-10, std::move(kc)});
    }
  }
}

// The self-check cases of the Transformer's layer norm, softmax and AdamW.
void add_transformer_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  // Transformer pieces at the model's widths: layer norm over d = 128, attention softmax over 10 keys with a
  // keep mask per frame, one AdamW step. Several outputs share one poisoned output tensor.
  {
    const uint32_t rows = 50, cols = 128;
    const size_t n = size_t(rows) * cols;
    KernelCase fwd, bwd;
    fwd.inputs = bwd.inputs = {random_vector(n, seed + 30, -3, 3), random_vector(cols, seed + 31, 0.5f, 1.5f),
                               random_vector(cols, seed + 32), random_vector(n, seed + 33)};
    fwd.output_size = n + 2 * rows;
    fwd.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor y = out.slice(0, n), mean = out.slice(n, rows), rstd = out.slice(n + rows, rows);
      be.layernorm({rows, cols}, in[0], in[1], in[2], y, mean, rstd);
    };
    bwd.output_size = n + 2 * cols;
    bwd.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor y = be.tensor(n), mean = be.tensor(rows), rstd = be.tensor(rows);
      be.layernorm({rows, cols}, in[0], in[1], in[2], y, mean, rstd);
      Tensor dx = out.slice(0, n), dg = out.slice(n, cols), db = out.slice(n + cols, cols);
      be.layernorm_backward({rows, cols}, in[0], in[1], mean, rstd, in[3], dx, dg, db);
    };
    cases.push_back({"layernorm", "50x128", 1e-10, std::move(fwd)});
    cases.push_back({"layernorm_bwd", "50x128", 1e-9, std::move(bwd)});
  }
  {
    const uint32_t rows = 64, cols = 10, per = 8;
    KernelCase fwd, bwd;
    std::vector<float> keep = random_vector((rows / per) * cols, seed + 41, 0.0f, 1.0f);
    for (auto& k : keep) k = k < 0.2f ? 0.0f : 1.0f;
    fwd.inputs = bwd.inputs = {random_vector(size_t(rows) * cols, seed + 40, -4, 4), keep,
                               random_vector(size_t(rows) * cols, seed + 42)};
    fwd.output_size = bwd.output_size = size_t(rows) * cols;
    const SoftmaxOp op{rows, cols, 0.35f, per};
    fwd.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) { be.softmax(op, in[0], &in[1], out); };
    bwd.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor y = be.tensor(size_t(rows) * cols);
      be.softmax(op, in[0], &in[1], y);
      be.softmax_backward(op, y, in[2], out);
    };
    cases.push_back({"softmax", "64x10 masked", 1e-10, std::move(fwd)});
    cases.push_back({"softmax_bwd", "64x10 masked", 1e-9, std::move(bwd)});
  }
  {
    const size_t n = 1001;
    KernelCase kc;
    kc.inputs = {random_vector(n, seed + 50), random_vector(n, seed + 51)};
    kc.output_size = 3 * n;
    kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor p = out.slice(0, n), m = out.slice(n, n), v = out.slice(2 * n, n);
      be.copy(in[0], p);
      be.fill(m, 0.0f);
      be.fill(v, 0.0f);
      be.adamw({.lr = 1e-2f, .weight_decay = 0.01f, .step = 1}, p, in[1], m, v);
      be.adamw({.lr = 1e-2f, .weight_decay = 0.01f, .step = 2}, p, in[1], m, v);
    };
    cases.push_back({"adamw", "n=1001, 2 steps", 1e-11, std::move(kc)});
  }
}

// The self-check cases of the losses L_3D (point_l2), L_p and L_s.
void add_loss_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  {
    const uint32_t n = 333;
    KernelCase kc;
    std::vector<float> mask = random_vector(n, seed + 62, 0.0f, 1.0f);
    for (auto& m : mask) m = m < 0.3f ? 0.0f : 1.0f;
    kc.inputs = {random_vector(3 * n, seed + 60, -50, 50), random_vector(3 * n, seed + 61, -50, 50), mask};
    kc.output_size = 4 * n;  // dist | grad
    kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor dist = out.slice(0, n), grad = out.slice(n, 3 * n);
      be.point_l2({n, 1.0f / n}, in[0], in[1], in[2], dist, grad);
    };
    cases.push_back({"point_l2", "n=333 masked", 1e-11, std::move(kc)});
  }
  {
    // L_p on 157 points (the demo model's count), 8 frames: neighbours j+1, j+3, j+7 (mod n), random weights.
    const uint32_t n = 157, frames = 8;
    std::vector<std::array<int, 3>> nb(n);
    for (uint32_t j = 0; j < n; ++j) nb[j] = {int((j + 1) % n), int((j + 3) % n), int((j + 7) % n)};
    const std::vector<float> wf = random_vector(4 * n, seed + 65, -0.5f, 1.5f);
    std::vector<double> w(3 * n), eta(n);
    for (uint32_t j = 0; j < n; ++j) {
      for (int q = 0; q < 3; ++q) w[3 * j + q] = wf[4 * j + q];
      eta[j] = 0.3 * wf[4 * j + 3];
    }
    const auto t = ref::position_consistency_tables(n, nb, w, eta);
    KernelCase kc;
    kc.inputs = {word_floats(t.neighbours), t.coef, word_floats(t.user_offset), word_floats(t.users),
                 random_vector(size_t(3) * n * frames, seed + 66, -2, 2)};
    kc.output_size = size_t(4) * n * frames;  // dist | grad
    kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor dist = out.slice(0, size_t(n) * frames), grad = out.slice(size_t(n) * frames, size_t(3) * n * frames);
      be.position_consistency({frames, n, 1.0f / n}, {in[0], in[1], in[2], in[3]}, in[4], dist, grad);
    };
    cases.push_back({"position_consistency", "157 points, 8 frames", 1e-10, std::move(kc)});
    // The second pass alone in the output: the gradient, each point's sum of its terms' contributions (its own
    // and its three neighbour roles), over 3 frames.
    const uint32_t gframes = 3;
    KernelCase gather;
    gather.inputs = {word_floats(t.neighbours), t.coef, word_floats(t.user_offset), word_floats(t.users),
                     random_vector(size_t(3) * n * gframes, seed + 67, -2, 2)};
    gather.output_size = size_t(3) * n * gframes;
    gather.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& grad) {
      Tensor dist = be.tensor(size_t(n) * gframes);
      be.position_consistency({gframes, n, 1.0f / n}, {in[0], in[1], in[2], in[3]}, in[4], dist, grad);
    };
    cases.push_back({"position_consistency_gather", "grad, 157 points, 3 frames", 1e-10, std::move(gather)});
  }
  {
    // L_s: 157 points (sigma 150 mm about the origin: partly outside the images, a few behind the cameras),
    // 6 frames of 5 views 40 x 30 px (the last frame's last slot empty), cameras 400 mm away with distortion;
    // distance transforms of a box.
    const uint32_t n = 157, frames = 6, views = 5, W = 40, H = 30;
    std::mt19937_64 rng(seed + 100);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<float> cams, dt;
    for (uint32_t r = 0; r < frames * views; ++r) {
      float rec[kSilhouetteCameraFloats];
      if (r == frames * views - 1) {
        ref::silhouette_empty_record(rec);
      } else {
        const double ax[3] = {u(rng), u(rng), u(rng)}, ang = 3.0 * u(rng);
        const double an = std::sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
        const double k[3] = {ax[0] / an, ax[1] / an, ax[2] / an}, c = std::cos(ang), s = std::sin(ang);
        const double R[9] = {c + k[0] * k[0] * (1 - c),        k[0] * k[1] * (1 - c) - k[2] * s, k[0] * k[2] * (1 - c) + k[1] * s,
                             k[1] * k[0] * (1 - c) + k[2] * s, c + k[1] * k[1] * (1 - c),        k[1] * k[2] * (1 - c) - k[0] * s,
                             k[2] * k[0] * (1 - c) - k[1] * s, k[2] * k[1] * (1 - c) + k[0] * s, c + k[2] * k[2] * (1 - c)};
        const double K[9] = {36, 0.2, 19.5, 0, 37, 14.5, 0, 0, 1}, d[5] = {-0.1, 0.01, 0.001, -0.001, 0.002};
        const double t[3] = {5 * u(rng), 5 * u(rng), 400 + 20 * u(rng)};
        ref::silhouette_camera_record(K, d, R, t, W, H, uint32_t(dt.size()), rec);
        const double x0 = 10 + 8 * u(rng), y0 = 8 + 5 * u(rng);
        for (uint32_t y = 0; y < H; ++y)
          for (uint32_t x = 0; x < W; ++x) {
            const double dx = std::max({x0 - x, 0.0, x - x0 - 12}), dy = std::max({y0 - y, 0.0, y - y0 - 8});
            dt.push_back(float(std::sqrt(dx * dx + dy * dy)));
          }
      }
      cams.insert(cams.end(), rec, rec + kSilhouetteCameraFloats);
    }
    std::vector<float> x = random_vector(size_t(3) * n * frames, seed + 101, -260.0f, 260.0f);
    // The loss and the gradient apart: the loss sums are far larger than the gradient's entries.
    for (bool gradient : {false, true}) {
      KernelCase kc;
      kc.inputs = {cams, dt, x};
      kc.output_size = gradient ? size_t(3) * n * frames : 2 * frames;
      kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
        Tensor other = be.tensor(gradient ? 2 * frames : size_t(3) * n * frames);
        be.silhouette_loss({frames, n, views}, in[0], in[1], in[2], gradient ? other : out, gradient ? out : other);
      };
      cases.push_back({"silhouette_loss", std::string(gradient ? "grad" : "loss") + ", 157 points, 6 x 5 views", 1e-10,
                       std::move(kc)});
    }
    // The per-frame pass over many points (64 at a time, 16 rounds): the loss sums of 1000 points in the same views.
    const uint32_t many = 1000;
    KernelCase reduce;
    reduce.inputs = {cams, dt, random_vector(size_t(3) * many * frames, seed + 102, -260.0f, 260.0f)};
    reduce.output_size = 2 * frames;
    reduce.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& loss) {
      Tensor grad = be.tensor(size_t(3) * many * frames);
      be.silhouette_loss({frames, many, views}, in[0], in[1], in[2], loss, grad);
    };
    cases.push_back({"silhouette_loss_reduce", "loss, 1000 points, 6 x 5 views", 1e-10, std::move(reduce)});
  }
}

// The self-check cases of the positional encoding.
void add_positional_encoding_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  {
    // The model's positional features: 157 tokens of 16 coordinates, 2 frequencies, into columns 3..66 of 67.
    const PositionalEncodingOp op{157, 16, 2, 157 * 4, 67, 3};
    KernelCase kc;
    kc.inputs = {random_vector(size_t(157) * 16, seed + 110, -1.0f, 1.0f)};
    kc.output_size = size_t(op.rows) * op.stride;
    kc.output_init = random_vector(kc.output_size, seed + 111);
    kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) { be.positional_encoding(op, in[0], out); };
    cases.push_back({"positional_encoding", "157 tokens x 4, E 16, L 2", 1e-10, std::move(kc)});
  }
}

// The self-check cases of the ARAP kernels.
void add_arap_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  // ARAP: the ring kernels on a bumpy grid (frames 4: the four-frame path; 3: one frame per invocation), and
  // a random substitution walk longer than one dispatch (vec4 and scalar columns).
  {
    const int nx = 7, ny = 6, n = nx * ny;
    std::vector<double> V;
    std::vector<int> F;
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) V.insert(V.end(), {3.0 * x, 2.5 * y + 0.3 * x, std::sin(0.7 * x) * std::cos(0.5 * y)});
    for (int y = 0; y + 1 < ny; ++y)
      for (int x = 0; x + 1 < nx; ++x) {
        const int a = y * nx + x;
        F.insert(F.end(), {a, a + 1, a + nx + 1, a, a + nx + 1, a + nx});
      }
    const auto ring = ref::arap_ring<float>(n, int(F.size() / 3), V.data(), F.data());
    const std::vector<float> offset = word_floats(ring.offset);
    for (uint32_t frames : {4u, 3u}) {
      for (bool local : {true, false}) {
        KernelCase kc;
        std::vector<float> in = random_vector(size_t(n) * frames * (local ? 3 : 6), seed + 70 + frames, -1.0f, 1.0f);
        if (local)  // bent and stretched copies of the grid, jittered
          for (int k = 0; k < n; ++k)
            for (uint32_t b = 0; b < frames; ++b)
              for (int d = 0; d < 3; ++d) {
                float& u = in[(size_t(k) * frames + b) * 3 + d];
                u = float(V[3 * k + d] * (1.0 + 0.25 * b) * (d == 2 && b % 2 ? -1 : 1)) + 0.3f * u;
              }
        kc.inputs = {offset, ring.local, ring.rhs, in};
        kc.output_size = size_t(n) * frames * (local ? 6 : 3);
        kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
          const ArapRingTensors rt{t[0], t[1], t[2]};
          if (local)
            be.arap_local({uint32_t(n), frames}, rt, t[3], out);
          else
            be.arap_rhs({uint32_t(n), frames}, rt, t[3], out);
        };
        cases.push_back({local ? "arap_local" : "arap_rhs", "42-vertex grid, " + std::to_string(frames) + " frames",
                         1e-10, std::move(kc)});
      }
    }
    for (uint32_t k : {8u, 3u}) {
      const uint32_t rows = 2500;
      std::mt19937_64 rng(seed + 80 + k);
      std::uniform_real_distribution<float> u(-1, 1);
      std::vector<uint32_t> order(rows), rw, ew;
      for (uint32_t r = 0; r < rows; ++r) order[r] = r;
      std::shuffle(order.begin(), order.end(), rng);
      for (uint32_t r = 0; r < rows; ++r) {
        const uint32_t count = r == 0 ? 0 : uint32_t(rng() % std::min<uint32_t>(r + 1, 31));
        for (uint32_t e = 0; e < count; ++e) {
          ew.push_back(std::bit_cast<uint32_t>(u(rng) * 0.5f / float(count)));
          ew.push_back(order[rng() % r]);
        }
        rw.insert(rw.end(), {uint32_t(ew.size() / 2), r, order[r], std::bit_cast<uint32_t>(1.0f + 0.5f * u(rng))});
      }
      KernelCase kc;
      const ref::ArapSubstBlocks bl = ref::arap_subst_blocks(rows, rw.data(), ew.data(), rows);
      kc.inputs = {word_floats(bl.block_words), word_floats(bl.entry_words), random_vector(size_t(rows) * k, seed + 90 + k)};
      kc.output_size = size_t(rows) * k;
      kc.run = [=, blocks = bl.blocks](Backend& be, std::vector<Tensor>& t, Tensor& x) {
        be.arap_subst({blocks, k, rows, rows}, t[0], t[1], t[2], x);
      };
      const std::string shape = "2500 rows, " + std::to_string(ew.size() / 2) + " entries, k=" + std::to_string(k);
      cases.push_back({"arap_subst", shape, 1e-10, std::move(kc)});
    }
  }
}

// The self-check cases of GaussianRat's rasteriser.
void add_splat_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  {
    // GaussianRat's projection (records) and its backward, 1000 Gaussians in front of a 160x120 camera, means
    // inside the image (so float and double keep the same ones); and the SSIM loss's gradient at 61x47.
    const uint32_t n = 1000;
    SplatCamera cam;
    cam.width = 160, cam.height = 120, cam.fx = cam.fy = 150, cam.cx = 79.5, cam.cy = 59.5;
    std::mt19937_64 rng(seed + 100);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> means, covs, opacity, colour, count;
    for (uint32_t i = 0; i < n; ++i) {
      const float z = 200 + 300 * u(rng), px = 10 + 140 * u(rng), py = 10 + 100 * u(rng);
      means.insert(means.end(), {(px - 79.5f) / 150 * z, (py - 59.5f) / 150 * z, z});
      const float a = 1 + 4 * u(rng), b = 1 + 4 * u(rng), c = 1 + 4 * u(rng), r = 0.8f * (u(rng) - 0.5f);
      covs.insert(covs.end(), {a * a, r * a * b, 0.3f * r * a * c, b * b, 0.0f, c * c});
      opacity.push_back(0.05f + 0.9f * u(rng));
      colour.insert(colour.end(), {u(rng), u(rng), u(rng)});
      count.push_back(std::bit_cast<float>(1u));
    }
    KernelCase fwd;
    fwd.inputs = {means, covs, opacity, colour};
    fwd.output_size = size_t(kSplatRecordFloats) * n;
    fwd.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& proj) {
      Tensor rect = be.tensor(4 * n), key = be.tensor(n), cnt = be.tensor(n);
      be.splat_project({n, cam}, t[0], t[1], t[2], t[3], proj, rect, key, cnt);
    };
    cases.push_back({"splat_project", "1000 Gaussians, 160x120", 1e-10, std::move(fwd)});
    KernelCase bwd;
    bwd.inputs = {means, covs, count, random_vector(size_t(kSplatRecordFloats) * n, seed + 101)};
    bwd.output_size = size_t(13) * n;
    bwd.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor dm = out.slice(0, 3 * n), dc = out.slice(3 * n, 6 * n), dop = out.slice(9 * n, n), dcol = out.slice(10 * n, 3 * n);
      be.splat_project_backward({n, cam}, t[0], t[1], t[2], t[3], dm, dc, dop, dcol);
    };
    cases.push_back({"splat_project_backward", "1000 Gaussians, 160x120", 1e-9, std::move(bwd)});
    // Degree-1 SH colour: the camera above; coefficients large enough that some channels clamp at 0.
    SplatShColourOp sh{n, {0, 0, 0}};
    const std::vector<float> base = random_vector(3 * n, seed + 104, 0.0f, 1.0f);
    const std::vector<float> sh1 = random_vector(9 * n, seed + 105, -1.0f, 1.0f);
    KernelCase shf;
    shf.inputs = {means, base, sh1};
    shf.output_size = 3 * size_t(n);
    shf.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& col) { be.splat_sh_colour(sh, t[0], t[1], t[2], col); };
    cases.push_back({"splat_sh_colour", "1000 Gaussians", 1e-10, std::move(shf)});
    KernelCase shb;
    shb.inputs = {means, base, sh1, random_vector(3 * size_t(n), seed + 106)};
    shb.output_size = size_t(15) * n;
    shb.output_init.assign(shb.output_size, 0.0f);
    {  // d_base and d_sh1 poisoned (written), d_means holds a projection gradient it adds to
      const std::vector<float> dm0 = random_vector(3 * size_t(n), seed + 107);
      for (size_t k = 0; k < 12 * size_t(n); ++k) shb.output_init[k] = std::numeric_limits<float>::quiet_NaN();
      std::copy(dm0.begin(), dm0.end(), shb.output_init.begin() + 12 * size_t(n));
    }
    shb.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor db = out.slice(0, 3 * n), ds = out.slice(3 * n, 9 * n), dm = out.slice(12 * n, 3 * n);
      be.splat_sh_colour_backward(sh, t[0], t[1], t[2], t[3], db, ds, dm);
    };
    cases.push_back({"splat_sh_colour_backward", "1000 Gaussians", 1e-9, std::move(shb)});
    const uint32_t w = 61, h = 47;
    KernelCase ssim;
    ssim.inputs = {random_vector(3 * w * h, seed + 102, 0.0f, 1.0f), random_vector(3 * w * h, seed + 103, 0.0f, 1.0f)};
    ssim.output_size = 3 * w * h;
    ssim.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& d) {
      Tensor sums = be.tensor(2);
      be.splat_ssim({w, h, 0.8f}, t[0], t[1], sums, &d);
    };
    cases.push_back({"splat_ssim", "61x47, gradient", 1e-9, std::move(ssim)});
    // The separable blur (four pixels of a line per invocation) at lines that are not a multiple of 4: the loss
    // sums alone (the blur of the five maps, no gradient pass); then the gradient pass at that size.
    const uint32_t bw = 37, bh = 23;
    const std::vector<float> bx = random_vector(3 * bw * bh, seed + 108, 0.0f, 1.0f),
                             by = random_vector(3 * bw * bh, seed + 109, 0.0f, 1.0f);
    KernelCase blur;
    blur.inputs = {bx, by};
    blur.output_size = 2;
    blur.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& sums) { be.splat_ssim({bw, bh, 0.8f}, t[0], t[1], sums, nullptr); };
    cases.push_back({"splat_ssim_blur", "37x23, loss sums", 1e-10, std::move(blur)});
    KernelCase grad;
    grad.inputs = {bx, by};
    grad.output_size = 3 * bw * bh;
    grad.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& d) {
      Tensor sums = be.tensor(2);
      be.splat_ssim({bw, bh, 0.3f}, t[0], t[1], sums, &d);
    };
    cases.push_back({"splat_ssim_grad", "37x23, gradient, l1 0.3", 1e-9, std::move(grad)});
  }
}


// Word outputs (indices, counts) compared exactly: each word as its two 16-bit halves, values a float holds exactly,
// so that the normalised error is 0 only when every word is equal (tolerance 0).
void words_as_values(Backend& be, const Tensor& words, Tensor out) {
  const std::vector<uint32_t> w = be.read_u32(words);
  std::vector<float> v(2 * w.size());
  for (size_t i = 0; i < w.size(); ++i) v[2 * i] = float(w[i] >> 16), v[2 * i + 1] = float(w[i] & 0xffffu);
  be.write(out, v);
}

std::vector<float> read_floats(Backend& be, const Tensor& t) { return be.read(t); }

// A word output of n entries poisoned as run_case poisons float outputs (a word left unwritten reads 0x7fc00000).
Tensor poisoned(Backend& be, size_t n) {
  Tensor t = be.tensor(n);
  be.fill(t, std::numeric_limits<float>::quiet_NaN());
  return t;
}

// GaussianRat's rasteriser chain (as splat/rasterize.cpp composes it) run once on the ref backend: each stage's
// case then starts from the ref's outputs of the stages before it.
struct SplatChain {
  uint32_t n = 0, m = 0, tiles = 0, tiles_x = 0, max_len = 0;
  SplatRasterizeOp raster;
  std::vector<float> proj, count, rect, order, offsets, tile, gaussian, sorted_tile, sorted_value, ranges,
      sorted_gaussian, slot_of, final_T, last, d_image, slots;
};

SplatChain splat_chain(uint64_t seed) {
  // 400 Gaussians before a 70x50 camera (5 x 4 tiles, the last column and row partial), some means outside the
  // image and some large enough to cover several tiles.
  auto be = make_ref_backend();
  SplatChain c;
  const uint32_t n = 400, W = 70, H = 50;
  SplatCamera cam;
  cam.width = W, cam.height = H, cam.fx = cam.fy = 60, cam.cx = 34.5, cam.cy = 24.5;
  std::mt19937_64 rng(seed + 120);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> means, covs, opacity, colour;
  for (uint32_t i = 0; i < n; ++i) {
    const float z = 150 + 300 * u(rng), px = -5 + 80 * u(rng), py = -5 + 60 * u(rng);
    means.insert(means.end(), {(px - 34.5f) / 60 * z, (py - 24.5f) / 60 * z, z});
    const float a = 1 + 7 * u(rng), b = 1 + 7 * u(rng), cz = 1 + 4 * u(rng), r = 0.8f * (u(rng) - 0.5f);
    covs.insert(covs.end(), {a * a, r * a * b, 0.3f * r * a * cz, b * b, 0.0f, cz * cz});
    opacity.push_back(0.05f + 0.9f * u(rng));
    colour.insert(colour.end(), {u(rng), u(rng), u(rng)});
  }
  c.n = n, c.tiles = cam.tiles(), c.tiles_x = cam.tiles_x();
  Tensor proj = be->tensor(size_t(kSplatRecordFloats) * n), rect = be->tensor(4 * n), key = be->tensor(n),
         count = be->tensor(n), sorted_key = be->tensor(n), order = be->tensor(n), offsets = be->tensor(n + 1);
  be->splat_project({n, cam}, be->tensor(means), be->tensor(covs), be->tensor(opacity), be->tensor(colour), proj, rect,
                    key, count);
  be->splat_sort({n, 32}, key, nullptr, sorted_key, order);
  be->splat_scan({n}, count, &order, offsets);
  c.m = be->read_u32(offsets.slice(n, 1))[0];
  const uint32_t m = c.m, bits = std::max(1, int(std::bit_width(c.tiles - 1)));
  Tensor tile = be->tensor(m), gaussian = be->tensor(m), sorted_tile = be->tensor(m), sorted_value = be->tensor(m),
         ranges = be->tensor(2 * c.tiles), sorted_gaussian = be->tensor(m), slot_of = be->tensor(m);
  be->splat_expand({n, c.tiles_x, m}, rect, order, offsets, tile, gaussian);
  be->splat_sort({m, bits}, tile, nullptr, sorted_tile, sorted_value);
  be->splat_tile_ranges({m, c.tiles}, sorted_tile, sorted_value, gaussian, ranges, sorted_gaussian, slot_of);
  const std::vector<uint32_t> r = be->read_u32(ranges);
  for (uint32_t t = 0; t < c.tiles; ++t) c.max_len = std::max(c.max_len, r[2 * t + 1] - r[2 * t]);
  c.raster.width = W, c.raster.height = H, c.raster.intersections = m, c.raster.max_tile_len = c.max_len;
  c.raster.background[0] = 0.1f, c.raster.background[1] = 0.2f, c.raster.background[2] = 0.3f;
  Tensor image = be->tensor(3 * W * H), final_T = be->tensor(W * H), last = be->tensor(W * H);
  be->splat_rasterize(c.raster, proj, ranges, sorted_gaussian, image, final_T, last);
  c.d_image = random_vector(3 * W * H, seed + 121);
  Tensor slots = be->tensor(size_t(kSplatRecordFloats) * m);
  be->splat_rasterize_backward(c.raster, proj, ranges, sorted_gaussian, final_T, last, be->tensor(c.d_image), slots);
  for (auto [t, v] : {std::pair{&proj, &c.proj}, {&count, &c.count}, {&rect, &c.rect}, {&order, &c.order},
                      {&offsets, &c.offsets}, {&tile, &c.tile}, {&gaussian, &c.gaussian}, {&sorted_tile, &c.sorted_tile},
                      {&sorted_value, &c.sorted_value}, {&ranges, &c.ranges}, {&sorted_gaussian, &c.sorted_gaussian},
                      {&slot_of, &c.slot_of}, {&final_T, &c.final_T}, {&last, &c.last}, {&slots, &c.slots}})
    *v = read_floats(*be, *t);
  return c;
}

// The self-check cases of the rasteriser's stages after the projection: scan, the radix sort's two passes, expand,
// tile ranges, blending forward and backward, and the gather of the gradient records.
void add_splat_stage_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  const SplatChain c = splat_chain(seed);
  const uint32_t n = c.n, m = c.m, tiles = c.tiles, tiles_x = c.tiles_x;
  const std::string scene = "400 Gaussians, 70x50, " + std::to_string(m) + " intersections";
  {
    KernelCase kc;  // the chain's scan: tile counts in depth order
    kc.inputs = {c.count, c.order};
    kc.output_size = 2 * size_t(n + 1);
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor offsets = poisoned(be, n + 1);
      be.splat_scan({n}, t[0], &t[1], offsets);
      words_as_values(be, offsets, out);
    };
    cases.push_back({"splat_scan", "400 counts in depth order", 0, std::move(kc)});
  }
  {
    KernelCase kc;  // 70000 words: chunk sums scanned recursively twice
    const uint32_t words = 70000;
    std::mt19937_64 rng(seed + 122);
    std::vector<uint32_t> w(words);
    for (auto& x : w) x = uint32_t(rng() % 16);
    kc.inputs = {word_floats(w)};
    kc.output_size = 2 * size_t(words + 1);
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor offsets = poisoned(be, words + 1);
      be.splat_scan({words}, t[0], nullptr, offsets);
      words_as_values(be, offsets, out);
    };
    cases.push_back({"splat_scan", "70000 words", 0, std::move(kc)});
  }
  for (bool scatter : {false, true}) {
    // splat_sort_count: 20000 full 32-bit keys (8 passes), values 0 … n − 1; splat_sort_scatter: 5000 pairs by
    // 12 bits, keys drawn from 300 (many equal: the order of equal keys shows stability), values given.
    const uint32_t count = scatter ? 5000 : 20000, bits = scatter ? 12 : 32;
    std::mt19937_64 rng(seed + (scatter ? 124 : 123));
    std::vector<uint32_t> keys(count), values(count);
    for (uint32_t i = 0; i < count; ++i) {
      keys[i] = scatter ? uint32_t(rng() % 300) * 13 : uint32_t(rng());
      values[i] = uint32_t(rng());
    }
    KernelCase kc;
    kc.inputs = {word_floats(keys), word_floats(values)};
    kc.output_size = 4 * size_t(count);
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor k = poisoned(be, count), v = poisoned(be, count);
      be.splat_sort({count, bits}, t[0], scatter ? &t[1] : nullptr, k, v);
      words_as_values(be, k, out.slice(0, 2 * size_t(count)));
      words_as_values(be, v, out.slice(2 * size_t(count), 2 * size_t(count)));
    };
    cases.push_back({scatter ? "splat_sort_scatter" : "splat_sort_count",
                     scatter ? "5000 pairs, 12 bits, equal keys" : "20000 keys, 32 bits", 0, std::move(kc)});
  }
  {
    KernelCase kc;
    kc.inputs = {c.rect, c.order, c.offsets};
    kc.output_size = 4 * size_t(m);
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor tile = poisoned(be, m), gaussian = poisoned(be, m);
      be.splat_expand({n, tiles_x, m}, t[0], t[1], t[2], tile, gaussian);
      words_as_values(be, tile, out.slice(0, 2 * size_t(m)));
      words_as_values(be, gaussian, out.slice(2 * size_t(m), 2 * size_t(m)));
    };
    cases.push_back({"splat_expand", scene, 0, std::move(kc)});
  }
  {
    KernelCase kc;
    kc.inputs = {c.sorted_tile, c.sorted_value, c.gaussian};
    kc.output_size = 4 * size_t(tiles) + 4 * size_t(m);
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor ranges = poisoned(be, 2 * tiles), sg = poisoned(be, m), slot = poisoned(be, m);
      be.splat_tile_ranges({m, tiles}, t[0], t[1], t[2], ranges, sg, slot);
      words_as_values(be, ranges, out.slice(0, 4 * size_t(tiles)));
      words_as_values(be, sg, out.slice(4 * size_t(tiles), 2 * size_t(m)));
      words_as_values(be, slot, out.slice(4 * size_t(tiles) + 2 * size_t(m), 2 * size_t(m)));
    };
    cases.push_back({"splat_tile_ranges", scene, 0, std::move(kc)});
  }
  const SplatRasterizeOp raster = c.raster;
  const size_t np = size_t(raster.width) * raster.height;
  {
    // The image and the final transmittance (the last contributor may differ at a pixel whose α sits on 1/255 in
    // float and double; the backward case below takes the ref's).
    KernelCase kc;
    kc.inputs = {c.proj, c.ranges, c.sorted_gaussian};
    kc.output_size = 4 * np;
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
      Tensor image = out.slice(0, 3 * np), T = out.slice(3 * np, np), last = be.tensor(np);
      be.splat_rasterize(raster, t[0], t[1], t[2], image, T, last);
    };
    cases.push_back({"splat_rasterize", scene + ", image and T", 1e-9, std::move(kc)});
  }
  {
    KernelCase kc;
    kc.inputs = {c.proj, c.ranges, c.sorted_gaussian, c.final_T, c.last, c.d_image};
    kc.output_size = size_t(kSplatRecordFloats) * m;
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& slots) {
      be.splat_rasterize_backward(raster, t[0], t[1], t[2], t[3], t[4], t[5], slots);
    };
    cases.push_back({"splat_rasterize_backward", scene, 1e-9, std::move(kc)});
  }
  {
    KernelCase kc;
    kc.inputs = {c.order, c.offsets, c.slot_of, c.slots};
    kc.output_size = size_t(kSplatRecordFloats) * n;
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& grad) { be.splat_gather({n, m}, t[0], t[1], t[2], t[3], grad); };
    cases.push_back({"splat_gather", scene, 1e-10, std::move(kc)});
  }
}

// The self-check cases of densification's compaction: 20000 Gaussians, 95 % kept and 5 % of the kept with a child
// (as bench_splat_compact.cpp), rows of 3 with a delta on the children and of 4 with zero children (Adam moments).
void add_splat_compact_cases(std::vector<NamedCase>& cases, uint64_t seed) {
  const uint32_t n = 20000;
  std::mt19937_64 rng(seed + 130);
  std::bernoulli_distribution keep(0.95), child(0.05);
  std::vector<uint32_t> flags(2 * size_t(n), 0), offsets(2 * size_t(n) + 1, 0);
  for (uint32_t i = 0; i < n; ++i) {
    flags[i] = keep(rng);
    flags[n + i] = flags[i] && child(rng);
  }
  for (size_t j = 0; j < flags.size(); ++j) offsets[j + 1] = offsets[j] + flags[j];
  const uint32_t rows = offsets.back();
  for (bool zero_children : {false, true}) {
    const uint32_t cols = zero_children ? 4 : 3;
    KernelCase kc;
    kc.inputs = {random_vector(size_t(n) * cols, seed + 131 + cols), word_floats(flags), word_floats(offsets),
                 random_vector(size_t(n) * cols, seed + 135 + cols)};
    kc.output_size = size_t(rows) * cols;
    kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& dst) {
      be.splat_compact({n, cols, rows, zero_children}, t[0], t[1], t[2], zero_children ? nullptr : &t[3], dst);
    };
    cases.push_back({"splat_compact",
                     std::to_string(n) + " x " + std::to_string(cols) + (zero_children ? ", zero children" : ", delta"), 0,
                     std::move(kc)});
  }
}
}  // namespace

std::vector<NamedCase> standard_cases(uint64_t seed) {
  std::vector<NamedCase> cases;  // in this order in every self-check table
  add_gemm_cases(cases, seed);
  add_elementwise_cases(cases, seed);
  add_reduce_cases(cases, seed);
  add_transformer_cases(cases, seed);
  add_loss_cases(cases, seed);
  add_positional_encoding_cases(cases, seed);
  add_arap_cases(cases, seed);
  add_splat_cases(cases, seed);
  add_splat_stage_cases(cases, seed);
  add_splat_compact_cases(cases, seed);
  return cases;
}

std::vector<SelfCheckRow> selfcheck(std::shared_ptr<gpu::Context> context, uint64_t seed) {
  auto vk = make_vk_backend(std::move(context));
  auto ref = make_ref_backend();
  std::vector<SelfCheckRow> rows;
  for (auto& c : standard_cases(seed)) {
    auto want = run_case(*ref, c.kc);
    auto got = run_case(*vk, c.kc);
    double err = normalised_error(got, want);
    rows.push_back({c.kernel, c.shape, err, c.tolerance, err <= c.tolerance});
  }
  return rows;
}

}  // namespace ratbody
