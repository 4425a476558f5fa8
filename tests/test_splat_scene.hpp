// Seeded random Gaussian scenes for the rasteriser's tests (tests/test_splat_*.cpp), and the whole render and its
// backward composed from the double references of kernels_ref/splat_*.hpp (for central differences).
#pragma once
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "kernels_ref/splat_project.hpp"
#include "kernels_ref/splat_rasterize.hpp"
#include "kernels_ref/splat_sort.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/splat/rasterize.hpp"

namespace ratbody::test {

struct SplatScene {
  splat::PinholeCamera camera;
  uint32_t n = 0;
  std::vector<double> means, covs, opacity, colour;
};

// A camera looking along +z of the world from the origin, slightly rotated.
inline splat::PinholeCamera splat_camera(uint32_t width, uint32_t height, double f) {
  splat::PinholeCamera c;
  c.width = width, c.height = height, c.fx = f, c.fy = f * 1.02, c.cx = 0.5 * width - 0.3, c.cy = 0.5 * height + 0.2;
  const double a = 0.1, b = -0.07;  // rotation about y then x
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
  // R = Rx(b) Ry(a)
  c.R = {ca, 0, sa, sb * sa, cb, -sb * ca, -cb * sa, sb, cb * ca};
  c.t = {3.0, -2.0, 5.0};
  c.near = 10.0;
  return c;
}

// n Gaussians spread around the view. margin_px keeps means inside the image by that many pixels (0: anywhere,
// some off screen and some behind the near plane); scales in mm; opacities in [op_lo, op_hi].
inline SplatScene splat_scene(uint32_t n, uint64_t seed, const splat::PinholeCamera& cam, double margin_px = -1,
                              double scale_lo = 1.0, double scale_hi = 8.0, double op_lo = 0.02, double op_hi = 0.98,
                              double z_lo = 150, double z_hi = 600) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  SplatScene s;
  s.camera = cam, s.n = n;
  s.means.resize(3 * n), s.covs.resize(6 * n), s.opacity.resize(n), s.colour.resize(3 * n);
  for (uint32_t i = 0; i < n; ++i) {
    double z = z_lo + (z_hi - z_lo) * u01(rng);
    double px, py;
    if (margin_px >= 0) {
      px = margin_px + (cam.width - 2 * margin_px) * u01(rng);
      py = margin_px + (cam.height - 2 * margin_px) * u01(rng);
    } else {
      px = -0.3 * cam.width + 1.6 * cam.width * u01(rng);
      py = -0.3 * cam.height + 1.6 * cam.height * u01(rng);
      if (i % 17 == 3) z = cam.near * u01(rng);  // some at or behind the near plane
      if (i % 23 == 5) px = -3.0 * cam.width;    // far outside: the Jacobian clamp acts
    }
    // camera-space point, then world X = Rᵀ (x − t)
    const double xc[3] = {(px - cam.cx) / cam.fx * z, (py - cam.cy) / cam.fy * z, z};
    for (int k = 0; k < 3; ++k) {
      double v = 0;
      for (int r = 0; r < 3; ++r) v += cam.R[3 * r + k] * (xc[r] - cam.t[r]);
      s.means[3 * i + k] = v;
    }
    // Σ = Q diag(σ²) Qᵀ with a random rotation Q (from a random unit quaternion).
    double q[4];
    double qn = 0;
    for (double& v : q) v = u01(rng) - 0.5, qn += v * v;
    for (double& v : q) v /= std::sqrt(qn);
    const double w = q[0], x = q[1], y = q[2], zq = q[3];
    const double Q[9] = {1 - 2 * (y * y + zq * zq), 2 * (x * y - w * zq), 2 * (x * zq + w * y),
                         2 * (x * y + w * zq),     1 - 2 * (x * x + zq * zq), 2 * (y * zq - w * x),
                         2 * (x * zq - w * y),     2 * (y * zq + w * x),     1 - 2 * (x * x + y * y)};
    double sig[3];
    for (double& v : sig) v = scale_lo + (scale_hi - scale_lo) * u01(rng);
    double S[9];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        double v = 0;
        for (int k = 0; k < 3; ++k) v += Q[3 * a + k] * sig[k] * sig[k] * Q[3 * b + k];
        S[3 * a + b] = v;
      }
    const double up[6] = {S[0], S[1], S[2], S[4], S[5], S[8]};
    for (int k = 0; k < 6; ++k) s.covs[6 * i + k] = up[k];
    s.opacity[i] = op_lo + (op_hi - op_lo) * u01(rng);
    for (int k = 0; k < 3; ++k) s.colour[3 * i + k] = u01(rng);
  }
  return s;
}

// n faint Gaussians (σ 1.5 px, opacity 0.0045-0.0055) over the centre of tile (1, 1) of a 48 × 40 image: with
// n = 40000 one tile's list is longer than 32768 and blended Gaussians lie deep in it (tests/test_splat_rasterize.cpp,
// test_splat_backward.cpp).
inline SplatScene one_tile_scene(uint32_t n) {
  SplatScene s;
  s.camera.width = 48, s.camera.height = 40, s.camera.fx = s.camera.fy = 100, s.camera.cx = 24, s.camera.cy = 20;
  s.camera.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  s.camera.t = {0, 0, 0};
  s.n = n;
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double z = 500;
  for (uint32_t i = 0; i < n; ++i) {
    const double px = 20 + 8 * u(rng), py = 18 + 8 * u(rng);  // tile (1, 1): pixels 16…31
    s.means.insert(s.means.end(), {(px - 24) / 100 * z, (py - 20) / 100 * z, z + 100 * u(rng)});
    const double sig = 1.5 * z / 100;
    s.covs.insert(s.covs.end(), {sig * sig, 0, 0, sig * sig, 0, sig * sig});
    s.opacity.push_back(0.0045 + 0.001 * u(rng));
    s.colour.insert(s.colour.end(), {u(rng), double(i % 7) / 7, double(i % 3) / 3});
  }
  return s;
}

inline std::vector<float> to_float(const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); }
inline std::vector<double> to_double(const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); }

inline splat::GaussiansWorld upload(Backend& be, const SplatScene& s) {
  return {s.n, be.tensor(to_float(s.means)), be.tensor(to_float(s.covs)), be.tensor(to_float(s.opacity)),
          be.tensor(to_float(s.colour))};
}

inline SplatCamera camera_op(const splat::PinholeCamera& c) {
  SplatCamera s;
  s.width = c.width, s.height = c.height, s.fx = c.fx, s.fy = c.fy, s.cx = c.cx, s.cy = c.cy, s.near = c.near;
  for (int i = 0; i < 9; ++i) s.R[i] = c.R[i];
  for (int i = 0; i < 3; ++i) s.t[i] = c.t[i];
  s.clamp_x = c.clamp_x, s.clamp_y = c.clamp_y;
  return s;
}

inline std::vector<float> words_as_floats(const std::vector<uint32_t>& w) {
  std::vector<float> f(w.size());
  std::memcpy(f.data(), w.data(), w.size() * sizeof(float));
  return f;
}

// The whole forward and backward in double through the references (what the ref backend does, without floats);
// `cut` the rasteriser's cut-offs (SplatCutoffs::none() to switch them off, the backends' defaults otherwise).
struct DoubleRender {
  uint32_t n = 0, m = 0;
  SplatCamera cam;
  std::vector<double> proj, image, final_T;
  std::vector<uint32_t> rect, key, count, order, offsets, ranges, sorted_gaussian, slot_of, last;
};

inline DoubleRender render_double(const SplatScene& s, const std::array<float, 3>& bg = {0, 0, 0},
                                  const ref::SplatCutoffs& cut = {}) {
  DoubleRender r;
  r.n = s.n, r.cam = camera_op(s.camera);
  const uint32_t n = s.n;
  r.proj.resize(kSplatRecordFloats * n), r.rect.resize(4 * n), r.key.resize(n), r.count.resize(n);
  ref::splat_project<double>({n, r.cam}, s.means.data(), s.covs.data(), s.opacity.data(), s.colour.data(), r.proj.data(),
                             r.rect.data(), r.key.data(), r.count.data(), cut);
  std::vector<uint32_t> sk(n);
  r.order.resize(n);
  ref::splat_sort({n, 32}, r.key.data(), nullptr, sk.data(), r.order.data());
  r.offsets.resize(n + 1);
  ref::splat_scan({n}, r.count.data(), r.order.data(), r.offsets.data());
  r.m = r.offsets[n];
  std::vector<uint32_t> tile(r.m), gauss(r.m), st(r.m), sv(r.m);
  ref::splat_expand({n, r.cam.tiles_x(), r.m}, r.rect.data(), r.order.data(), r.offsets.data(), tile.data(), gauss.data());
  const uint32_t tiles = r.cam.tiles();
  ref::splat_sort({r.m, uint32_t(std::max(1, int(std::bit_width(tiles - 1))))}, tile.data(), nullptr, st.data(), sv.data());
  r.ranges.resize(2 * tiles), r.sorted_gaussian.resize(r.m), r.slot_of.resize(r.m);
  ref::splat_tile_ranges({r.m, tiles}, st.data(), sv.data(), gauss.data(), r.ranges.data(), r.sorted_gaussian.data(),
                         r.slot_of.data());
  SplatRasterizeOp op;
  op.width = s.camera.width, op.height = s.camera.height, op.intersections = r.m;
  for (int k = 0; k < 3; ++k) op.background[k] = bg[k];
  const size_t np = size_t(op.width) * op.height;
  r.image.resize(3 * np), r.final_T.resize(np), r.last.resize(np);
  ref::splat_rasterize<double>(op, r.proj.data(), r.ranges.data(), r.sorted_gaussian.data(), r.image.data(),
                               r.final_T.data(), r.last.data(), cut);
  return r;
}

struct DoubleGrads {
  std::vector<double> means, covs, opacity, colour;
};
inline DoubleGrads render_backward_double(const SplatScene& s, const DoubleRender& r, const std::vector<double>& d_image,
                                          const std::array<float, 3>& bg = {0, 0, 0},
                                          const ref::SplatCutoffs& cut = {}) {
  SplatRasterizeOp op;
  op.width = s.camera.width, op.height = s.camera.height, op.intersections = r.m;
  for (int k = 0; k < 3; ++k) op.background[k] = bg[k];
  std::vector<double> slots(size_t(kSplatRecordFloats) * r.m), g2(size_t(kSplatRecordFloats) * s.n);
  ref::splat_rasterize_backward<double>(op, r.proj.data(), r.ranges.data(), r.sorted_gaussian.data(), r.final_T.data(),
                                        r.last.data(), d_image.data(), slots.data(), cut);
  ref::splat_gather<double>({s.n, r.m}, r.order.data(), r.offsets.data(), r.slot_of.data(), slots.data(), g2.data());
  DoubleGrads g;
  g.means.resize(3 * s.n), g.covs.resize(6 * s.n), g.opacity.resize(s.n), g.colour.resize(3 * s.n);
  ref::splat_project_backward<double>({s.n, r.cam}, s.means.data(), s.covs.data(), r.count.data(), g2.data(),
                                      g.means.data(), g.covs.data(), g.opacity.data(), g.colour.data());
  return g;
}

}  // namespace ratbody::test
