// GaussianRat's whole gradient chain in double precision through the references, against central differences:
// binding (splat/binding.hpp) → projection → sorts → blending → L = 0.8·L1 + 0.2·(1 − SSIM), and back: the loss's
// gradient → blending backward → gather → projection backward → binding backward, to every parameter and vertex.
//
// 1. Where no cut-off acts (big soft Gaussians over a small image: α in (1/255, 0.99) at every pixel, every box
//    the whole image, T far above 1e-4), every entry of every parameter field and every vertex coordinate.
// 2. The 48×40 grid scene on which the float chain (test_splat_train) came out 10-13 % below central differences
//    for the geometric fields: with the references' cut-offs switched off (SplatCutoffs::none()) the double chain
//    agrees with central differences; with them on, the same gap appears in double. The gap is the cut-offs'
//    jumps (docs/gaussianrat.md, "Gradients and the cut-offs"), not an error in a backward.
// 3. Case 1 with degree-1 SH colour (the view colour through kernels_ref/splat_sh.hpp, its backward into the SH
//    coefficients, the base colour and, through the view direction, the means): every field again, and sh1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>

#include "kernels_ref/splat_sh.hpp"
#include "kernels_ref/splat_ssim.hpp"
#include "ratbody/splat/binding.hpp"
#include "test_splat_grid.hpp"
#include "test_splat_scene.hpp"

namespace ratbody::test {
namespace {

using splat::BindingGradients;
using splat::BoundGaussians;
using splat::WorldGaussians;

struct Chain {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  BoundGaussians g;
  Eigen::VectorXd pose;
  splat::PinholeCamera camera;
  std::array<float, 3> bg{0, 0, 0};
  std::vector<double> target;  // height·width·3
};

SplatShColourOp sh_op(const splat::PinholeCamera& cam, uint32_t n) {
  SplatShColourOp op;
  op.n = n;
  const std::array<double, 3> c = splat::camera_centre(cam);
  for (int k = 0; k < 3; ++k) op.centre[k] = c[k];
  return op;
}

SplatScene world_scene(const WorldGaussians& w, const splat::PinholeCamera& cam) {
  SplatScene s;
  s.camera = cam, s.n = uint32_t(w.size());
  s.means.resize(3 * s.n), s.covs.resize(6 * s.n), s.opacity.resize(s.n), s.colour.resize(3 * s.n);
  for (uint32_t i = 0; i < s.n; ++i) {
    for (int k = 0; k < 3; ++k) s.means[3 * i + k] = w.means(i, k), s.colour[3 * i + k] = w.colour(i, k);
    for (int k = 0; k < 6; ++k) s.covs[6 * i + k] = w.covs(i, k);
    s.opacity[i] = w.opacity[i];
  }
  if (w.sh1.size() > 0) {  // the colour seen from this camera
    std::vector<double> sh1(9 * s.n);
    for (uint32_t i = 0; i < s.n; ++i)
      for (int k = 0; k < 9; ++k) sh1[9 * i + k] = w.sh1(i, k);
    const std::vector<double> base = s.colour;
    ref::splat_sh_colour<double>(sh_op(cam, s.n), s.means.data(), base.data(), sh1.data(), s.colour.data());
  }
  return s;
}

// L and, when asked, ∂L/∂image, through kernels_ref/splat_ssim.hpp in double.
double photometric(const Chain& c, const std::vector<double>& image, std::vector<double>* d_image = nullptr) {
  const SplatSsimOp op{c.camera.width, c.camera.height, 0.8f};
  double sums[2];
  if (d_image) d_image->assign(image.size(), 0.0);
  ref::splat_ssim<double>(op, image.data(), c.target.data(), sums, d_image ? d_image->data() : nullptr);
  const double N = double(image.size()), lam = op.l1_weight;
  return lam * sums[0] / N + (1 - lam) * (1 - sums[1] / N);
}

double world_loss(const Chain& c, const WorldGaussians& w, const ref::SplatCutoffs& cut) {
  return photometric(c, render_double(world_scene(w, c.camera), c.bg, cut).image);
}
double chain_loss(const Chain& c, const BoundGaussians& g, const Eigen::MatrixXd& V, const ref::SplatCutoffs& cut) {
  return world_loss(c, splat::bind(V, c.F, g, c.pose), cut);
}

struct ChainGradient {
  splat::WorldGradients world;  // ∂L/∂ the world Gaussians (the rasteriser's backward)
  BindingGradients bound;       // ∂L/∂ the parameters and vertices (then the binding's)
};
ChainGradient chain_gradient(const Chain& c, const ref::SplatCutoffs& cut) {
  const WorldGaussians wg = splat::bind(c.V, c.F, c.g, c.pose);
  const SplatScene s = world_scene(wg, c.camera);
  const DoubleRender r = render_double(s, c.bg, cut);
  std::vector<double> d_image;
  photometric(c, r.image, &d_image);
  DoubleGrads d = render_backward_double(s, r, d_image, c.bg, cut);
  Eigen::MatrixXd d_sh1;
  if (wg.sh1.size() > 0) {  // d.colour is ∂L/∂(view colour): through the SH stage to base, sh1 and the means
    const uint32_t n = s.n;
    std::vector<double> base(3 * n), sh1(9 * n), d_base(3 * n), ds(9 * n);
    for (uint32_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) base[3 * i + k] = wg.colour(i, k);
      for (int k = 0; k < 9; ++k) sh1[9 * i + k] = wg.sh1(i, k);
    }
    ref::splat_sh_colour_backward<double>(sh_op(c.camera, n), s.means.data(), base.data(), sh1.data(), d.colour.data(),
                                          d_base.data(), ds.data(), d.means.data());
    d.colour = d_base;
    d_sh1.resize(n, 9);
    for (uint32_t i = 0; i < n; ++i)
      for (int k = 0; k < 9; ++k) d_sh1(i, k) = ds[9 * i + k];
  }
  ChainGradient out;
  const int n = int(s.n);
  splat::WorldGradients& w = out.world;
  w.means.resize(n, 3), w.covs.resize(n, 6), w.opacity.resize(n), w.colour.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) w.means(i, k) = d.means[3 * i + k], w.colour(i, k) = d.colour[3 * i + k];
    for (int k = 0; k < 6; ++k) w.covs(i, k) = d.covs[6 * i + k];
    w.opacity[i] = d.opacity[i];
  }
  w.sh1 = d_sh1;
  out.bound = splat::bind_backward(c.V, c.F, c.g, c.pose, w);
  return out;
}

// Central differences of f for every entry of x (perturbed in place; the five-point stencil, step h·max(1, |x|),
// error O(h⁴) against roundoff O(ε/h)) against `analytic`: the largest |numeric − analytic| over the field,
// relative to the field's largest |analytic|.
template <class M>
double worst_entry_error(M& x, const M& analytic, const std::function<double()>& f, double h) {
  double worst = 0, scale = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) scale = std::max(scale, std::abs(analytic.data()[i]));
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double keep = x.data()[i], step = h * std::max(1.0, std::abs(keep));
    auto at = [&](double k) {
      x.data()[i] = keep + k * step;
      return f();
    };
    const double numeric = (at(-2) - 8 * at(-1) + 8 * at(1) - at(2)) / (12 * step);
    x.data()[i] = keep;
    worst = std::max(worst, std::abs(numeric - analytic.data()[i]));
  }
  return scale > 0 ? worst / scale : INFINITY;
}

// Big soft Gaussians, one per face of a 3×3-vertex patch (8 faces), over a 24×16 image: every Gaussian reaches
// every pixel with α well inside (1/255, 0.99), and eight layers leave T far above 1e-4. With `sh`, degree-1 SH
// coefficients in ±0.2 on base colours in 0.5 ± 0.2, so no channel comes near the clamp at 0.
Chain soft_chain(bool sh = false) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  Chain c;
  c.V.resize(9, 3);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) c.V.row(3 * j + i) << 12.0 * i - 12 + u(rng), 12.0 * j - 12 + u(rng), 2 * u(rng);
  c.F.resize(8, 3);
  int f = 0;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const int a = 3 * j + i, b = a + 1, cc = a + 3, d = cc + 1;
      c.F.row(f++) << a, b, d;
      c.F.row(f++) << a, d, cc;
    }
  splat::BindingInit init;
  init.seed = 3;
  c.g = splat::init_binding(8, 3, init);
  for (int i = 0; i < c.g.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      c.g.bary(i, k) = u(rng), c.g.log_scale(i, k) = 1.1 + 0.25 * u(rng), c.g.colour(i, k) = 0.5 + 0.4 * u(rng);
    c.g.offset[i] = 2 * u(rng);
    for (int k = 0; k < 3; ++k) c.g.pose_weights(i, k) = 0.5 * u(rng);
    for (int k = 0; k < 4; ++k) c.g.rotation(i, k) = u(rng);
    c.g.opacity[i] = -0.6 + 0.5 * u(rng);  // α 0.25-0.5
  }
  c.pose = Eigen::Vector3d(0.7, -0.4, 0.2);
  if (sh) {
    c.g.sh1.resize(c.g.size(), 9);
    for (int i = 0; i < c.g.size(); ++i) {
      for (int k = 0; k < 3; ++k) c.g.colour(i, k) = 0.5 + 0.2 * u(rng);
      for (int k = 0; k < 9; ++k) c.g.sh1(i, k) = 0.2 * u(rng);
    }
  }
  c.camera = look_at_origin({20, -30, 160}, 24, 16, 60);
  c.bg = {0.2f, 0.5f, 0.3f};
  // The target differs from the render by at least 0.05 in every value, so no |image − target| changes sign
  // under the small steps of the differences (the L1 term's kink).
  const std::vector<double> img = render_double(world_scene(splat::bind(c.V, c.F, c.g, c.pose), c.camera), c.bg).image;
  c.target.resize(img.size());
  for (size_t k = 0; k < img.size(); ++k) c.target[k] = img[k] + (k % 2 ? 1 : -1) * (0.05 + 0.1 * (u(rng) + 1));
  return c;
}

TEST(SplatChain, WholeChainMatchesCentralDifferencesWhereNoCutoffActs) {
  Chain c = soft_chain();
  // No cut-off acts, with room to spare: the render with the backends' cut-offs is the render without any, every
  // box is the whole image, and every α and T is well away from the thresholds.
  const SplatScene s = world_scene(splat::bind(c.V, c.F, c.g, c.pose), c.camera);
  const DoubleRender with = render_double(s, c.bg), without = render_double(s, c.bg, ref::SplatCutoffs::none());
  ASSERT_EQ(with.image, without.image);
  for (uint32_t i = 0; i < s.n; ++i) ASSERT_EQ(with.count[i], with.cam.tiles()) << "Gaussian " << i;
  double alpha_lo = 1, alpha_hi = 0, t_lo = 1;
  for (uint32_t py = 0; py < c.camera.height; ++py)
    for (uint32_t px = 0; px < c.camera.width; ++px) {
      t_lo = std::min(t_lo, with.final_T[py * c.camera.width + px]);
      for (uint32_t i = 0; i < s.n; ++i) {
        const double* r = with.proj.data() + size_t(i) * kSplatRecordFloats;
        const double du = r[0] - px, dv = r[1] - py;
        const double a = r[5] * std::exp(-0.5 * (r[2] * du * du + r[4] * dv * dv) - r[3] * du * dv);
        alpha_lo = std::min(alpha_lo, a), alpha_hi = std::max(alpha_hi, a);
      }
    }
  EXPECT_GT(alpha_lo, 3.0 / 255);
  EXPECT_LT(alpha_hi, 0.9);
  EXPECT_GT(t_lo, 1e-3);
  RecordProperty("alpha_range", std::to_string(alpha_lo) + " .. " + std::to_string(alpha_hi));
  std::printf("  every Gaussian at every pixel: alpha %.3f .. %.3f; T at least %.3f\n", alpha_lo, alpha_hi, t_lo);

  const ref::SplatCutoffs cut;  // the backends' own
  const ChainGradient grad = chain_gradient(c, cut);
  const BindingGradients& g = grad.bound;
  BoundGaussians p = c.g;
  Eigen::MatrixXd V = c.V;
  auto loss = [&] { return chain_loss(c, p, V, cut); };
  const double h = 3e-3;  // measured: every field within 4e-8 (1e-3: 1e-7, 1e-4: 1.3e-6 from roundoff)
  struct Field {
    const char* name;
    double error;
  };
  const Field fields[] = {
      {"bary", worst_entry_error(p.bary, g.params.bary, loss, h)},
      {"offset", worst_entry_error(p.offset, g.params.offset, loss, h)},
      {"pose_weights", worst_entry_error(p.pose_weights, g.params.pose_weights, loss, h)},
      {"log_scale", worst_entry_error(p.log_scale, g.params.log_scale, loss, h)},
      {"rotation", worst_entry_error(p.rotation, g.params.rotation, loss, h)},
      {"opacity", worst_entry_error(p.opacity, g.params.opacity, loss, h)},
      {"colour", worst_entry_error(p.colour, g.params.colour, loss, h)},
      {"vertices", worst_entry_error(V, g.vertices, loss, h)},
  };
  for (const Field& f : fields) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2e", f.error);
    RecordProperty(f.name, buf);
    std::printf("  %-13s worst |central difference - analytic| / largest |analytic| = %s\n", f.name, buf);
    EXPECT_LT(f.error, 1e-6) << f.name;
  }
}

// Degree-1 SH colour on the same scene: the view colour depends on the mean through the view direction, so the
// place fields and the vertices get a second path; sh1 and the base colour are checked entry by entry too.
TEST(SplatChain, ShChainMatchesCentralDifferencesWhereNoCutoffActs) {
  Chain c = soft_chain(true);
  const WorldGaussians w = splat::bind(c.V, c.F, c.g, c.pose);
  ASSERT_EQ(w.sh1.rows(), c.g.size());
  const SplatScene s = world_scene(w, c.camera);
  const DoubleRender with = render_double(s, c.bg), without = render_double(s, c.bg, ref::SplatCutoffs::none());
  ASSERT_EQ(with.image, without.image);
  // The SH terms change the colours (view dependence is there) and clamp none of them.
  double moved = 0, lowest = 1;
  for (uint32_t i = 0; i < s.n; ++i)
    for (int k = 0; k < 3; ++k) moved = std::max(moved, std::abs(s.colour[3 * i + k] - w.colour(i, k))),
                                lowest = std::min(lowest, s.colour[3 * i + k]);
  EXPECT_GT(moved, 0.05);
  EXPECT_GT(lowest, 0.05);
  const ref::SplatCutoffs cut;
  const ChainGradient grad = chain_gradient(c, cut);
  const BindingGradients& g = grad.bound;
  ASSERT_EQ(g.params.sh1.rows(), c.g.size());
  BoundGaussians p = c.g;
  Eigen::MatrixXd V = c.V;
  auto loss = [&] { return chain_loss(c, p, V, cut); };
  const double h = 3e-3;
  struct Field {
    const char* name;
    double error;
  };
  const Field fields[] = {
      {"bary", worst_entry_error(p.bary, g.params.bary, loss, h)},
      {"offset", worst_entry_error(p.offset, g.params.offset, loss, h)},
      {"pose_weights", worst_entry_error(p.pose_weights, g.params.pose_weights, loss, h)},
      {"log_scale", worst_entry_error(p.log_scale, g.params.log_scale, loss, h)},
      {"rotation", worst_entry_error(p.rotation, g.params.rotation, loss, h)},
      {"opacity", worst_entry_error(p.opacity, g.params.opacity, loss, h)},
      {"colour", worst_entry_error(p.colour, g.params.colour, loss, h)},
      {"sh1", worst_entry_error(p.sh1, g.params.sh1, loss, h)},
      {"vertices", worst_entry_error(V, g.vertices, loss, h)},
  };
  for (const Field& f : fields) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2e", f.error);
    RecordProperty(std::string("sh.") + f.name, buf);
    std::printf("  SH: %-13s worst |central difference - analytic| / largest |analytic| = %s\n", f.name, buf);
    EXPECT_LT(f.error, 1e-6) << f.name;
  }
  // The direction's part of the mean gradient is not negligible (else the test above would not see it missing).
  {
    const DoubleRender r = render_double(s, c.bg, cut);
    std::vector<double> d_image;
    photometric(c, r.image, &d_image);
    const DoubleGrads d = render_backward_double(s, r, d_image, c.bg, cut);  // the projection's part alone
    double full = 0, diff = 0;
    for (uint32_t i = 0; i < s.n; ++i)
      for (int k = 0; k < 3; ++k)
        full += std::pow(grad.world.means(i, k), 2), diff += std::pow(grad.world.means(i, k) - d.means[3 * i + k], 2);
    std::printf("  SH: the view direction's share of |dL/dmeans|: %.3f\n", std::sqrt(diff / full));
    EXPECT_GT(std::sqrt(diff / full), 1e-3);
  }
}

// test_splat_train's ChainedGradientMatchesDirectionalDifferences scene: the grid, its "true" Gaussians' render as
// the target, seen from (60, 0, 90) at 48×40; differentiated at the truth with opacity logits 0.3 (α 0.57) and
// 0.8× the colours. Its Gaussians are small (a few pixels), so their tails cross α = 1/255 inside the image.
Chain grid_chain() {
  const GridMesh m = grid_mesh();
  Chain c;
  c.V = m.V, c.F = m.F, c.pose = Eigen::VectorXd::Zero(2);
  const BoundGaussians truth = grid_truth(m.F);
  c.camera = look_at_origin({60, 0, 90}, 48, 40, 45);
  c.target = render_double(world_scene(splat::bind(c.V, c.F, truth, c.pose), c.camera), c.bg).image;
  c.g = truth;
  for (int i = 0; i < c.g.size(); ++i) c.g.opacity[i] = 0.3, c.g.colour.row(i) *= 0.8;
  return c;
}

// Central difference along the gradient itself, d = grad / max|grad|, step h: numeric / (grad·d) − 1.
template <class M>
double directional_gap(M& x, const M& grad, double h, const std::function<double()>& f) {
  const M d = grad / grad.cwiseAbs().maxCoeff(), x0 = x;
  x = x0 + h * d;
  const double lp = f();
  x = x0 - h * d;
  const double lm = f();
  x = x0;
  return (lp - lm) / (2 * h) / (grad.array() * d.array()).sum() - 1;
}

struct Gaps {
  std::vector<std::string> names;
  std::vector<double> gap;
};
// Every field of the grid chain, with the steps of test_splat_train (scaled by `step`), under the cut-offs `cut`.
Gaps grid_gaps(const ref::SplatCutoffs& cut, double step = 1) {
  Chain c = grid_chain();
  const ChainGradient grad = chain_gradient(c, cut);
  const BindingGradients& g = grad.bound;
  BoundGaussians p = c.g;
  Eigen::MatrixXd V = c.V;
  auto loss = [&] { return chain_loss(c, p, V, cut); };
  Gaps out;
  auto add = [&](const char* name, double gap) { out.names.push_back(name), out.gap.push_back(gap); };
  add("colour", directional_gap(p.colour, g.params.colour, 1e-2 * step, loss));
  add("opacity", directional_gap(p.opacity, g.params.opacity, 1e-2 * step, loss));
  add("log_scale", directional_gap(p.log_scale, g.params.log_scale, 1e-3 * step, loss));
  add("bary", directional_gap(p.bary, g.params.bary, 1e-2 * step, loss));
  add("offset", directional_gap(p.offset, g.params.offset, 2e-2 * step, loss));
  add("rotation", directional_gap(p.rotation, g.params.rotation, 3e-2 * step, loss));
  add("vertices", directional_gap(V, g.vertices, 2e-2 * step, loss));
  // The rasteriser alone, in world space.
  WorldGaussians w = splat::bind(c.V, c.F, c.g, c.pose);
  auto wloss = [&] { return world_loss(c, w, cut); };
  add("world.means", directional_gap(w.means, grad.world.means, 1e-2 * step, wloss));
  add("world.covs", directional_gap(w.covs, grad.world.covs, 1e-2 * step * w.covs.cwiseAbs().maxCoeff(), wloss));
  return out;
}

// Measured (and printed): with the cut-offs off, or with steps so small that no pixel crosses a threshold, the
// chain agrees with the differences to ≤ 1e-8; with the steps of test_splat_train, 3-14 % more than the gradient in
// every geometric field, all of it from the α ≥ 1/255 cut-off (that one alone gives the same gaps; the 0.99 clamp
// and the T stop alone give none's), and less as that threshold is lowered (1e-3: 1-4 %, 1e-4: under 0.3 %).
TEST(SplatChain, GridGapIsTheCutoffs) {
  const double a = ref::kSplatAlphaMin, m = ref::kSplatAlphaMax, t = ref::kSplatTMin;
  const ref::SplatCutoffs all{}, none = ref::SplatCutoffs::none(), alpha_only{a, 1, 0}, clamp_stop_only{0, m, t};
  struct Row {
    const char* name;
    Gaps gaps;
  };
  const Row rows[] = {
      {"all cut-offs (the backends')", grid_gaps(all)},
      {"all cut-offs, steps / 1000", grid_gaps(all, 1e-3)},
      {"none", grid_gaps(none)},
      {"none, steps / 1000", grid_gaps(none, 1e-3)},
      {"alpha_min 1/255 only", grid_gaps(alpha_only)},
      {"clamp 0.99 and T 1e-4 only", grid_gaps(clamp_stop_only)},
      {"alpha_min 1e-3 only", grid_gaps({1e-3, 1, 0})},
      {"alpha_min 1e-4 only", grid_gaps({1e-4, 1, 0})},
      {"alpha_min 1e-6 only", grid_gaps({1e-6, 1, 0})},
  };
  std::printf("  numeric / analytic - 1 along the gradient, steps of test_splat_train unless said:\n");
  for (const Row& r : rows) {
    std::printf("  %-29s", r.name);
    for (size_t k = 0; k < r.gaps.gap.size(); ++k) std::printf(" %s %+.1e", r.gaps.names[k].c_str(), r.gaps.gap[k]);
    std::printf("\n");
  }
  const Gaps &g_all = rows[0].gaps, &g_all_small = rows[1].gaps, &g_none = rows[2].gaps, &g_none_small = rows[3].gaps;
  for (size_t k = 0; k < g_all.gap.size(); ++k) {
    const std::string& f = g_all.names[k];
    // The gradient is the derivative of the loss: exact without the cut-offs, and with them between their jumps.
    EXPECT_LT(std::abs(g_none_small.gap[k]), 1e-6) << f;
    EXPECT_LT(std::abs(g_all_small.gap[k]), 1e-6) << f;
    // With the steps of test_splat_train the jumps add to the differences: every geometric field, not the colours
    // (which move no threshold). The steps' own curvature error is what "none" has at the same steps.
    const double from_cutoffs = g_all.gap[k] - g_none.gap[k];
    if (f == "colour")
      EXPECT_LT(std::abs(from_cutoffs), 1e-3) << f;
    else
      EXPECT_GT(from_cutoffs, 0.02) << f;
    // All of it is the α ≥ 1/255 cut-off.
    EXPECT_NEAR(rows[4].gaps.gap[k], g_all.gap[k], 1e-3) << f;
    EXPECT_NEAR(rows[5].gaps.gap[k], g_none.gap[k], 1e-3) << f;
  }
}

}  // namespace
}  // namespace ratbody::test
