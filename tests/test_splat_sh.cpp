// splat_sh_colour and splat_sh_colour_backward (degree-1 SH colour, kernels_ref/splat_sh.hpp): the kernels against
// the reference on seeded random Gaussians (some channels clamped at 0) with NaN-poisoned outputs; the reference's
// backward against central differences in double; a render with sh1 = 0 is the RGB render bit for bit; renders and
// their backward with sh1 give the same bytes three times on vk; the stage's view dependence; bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "kernels_ref/splat_sh.hpp"
#include "ratbody/check.hpp"
#include "support/vk_fixture.hpp"
#include "test_splat_scene.hpp"

using namespace ratbody;
using namespace ratbody::test;

namespace {

struct ShInputs {
  uint32_t n = 0;
  SplatShColourOp op;
  std::vector<double> means, base, sh1;
};

// Means around a camera centre at `centre`, base colours in [0, 1], coefficients in ±amp.
ShInputs sh_inputs(uint32_t n, uint64_t seed, double amp) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  ShInputs s;
  s.n = n;
  s.op.n = n;
  s.op.centre[0] = 12.5, s.op.centre[1] = -40.0, s.op.centre[2] = 300.0;
  for (uint32_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) s.means.push_back(s.op.centre[k] + 200.0 * u(rng));
    for (int k = 0; k < 3; ++k) s.base.push_back(u01(rng));
    for (int k = 0; k < 9; ++k) s.sh1.push_back(amp * u(rng));
  }
  return s;
}

std::vector<double> sh_forward(const ShInputs& s) {
  std::vector<double> c(3 * s.n);
  ref::splat_sh_colour<double>(s.op, s.means.data(), s.base.data(), s.sh1.data(), c.data());
  return c;
}

TEST(SplatSh, VkMatchesReferenceWithPoisonedOutputs) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const ShInputs s = sh_inputs(4099, seed, 1.0);
    const std::vector<float> dcol = random_vector(3 * s.n, seed + 10), dm0 = random_vector(3 * s.n, seed + 11);
    std::vector<std::vector<float>> out[2];
    int b = 0;
    for (auto& be : both_backends()) {
      const Tensor means = be->tensor(to_float(s.means)), base = be->tensor(to_float(s.base)), sh1 = be->tensor(to_float(s.sh1));
      Tensor colour = be->tensor(3 * s.n), d_base = be->tensor(3 * s.n), d_sh1 = be->tensor(9 * s.n);
      for (Tensor* t : {&colour, &d_base, &d_sh1}) be->fill(*t, std::numeric_limits<float>::quiet_NaN());
      Tensor d_means = be->tensor(dm0);  // the projection's gradient, added to
      be->splat_sh_colour(s.op, means, base, sh1, colour);
      be->splat_sh_colour_backward(s.op, means, base, sh1, be->tensor(dcol), d_base, d_sh1, d_means);
      out[b++] = {be->read(colour), be->read(d_base), be->read(d_sh1), be->read(d_means)};
    }
    const char* names[] = {"colour", "d_base", "d_sh1", "d_means"};
    for (int q = 0; q < 4; ++q) {
      size_t nan = 0;
      for (float v : out[0][q]) nan += std::isnan(v);
      EXPECT_EQ(nan, 0u) << names[q] << " left unwritten, seed " << seed;
      EXPECT_LE(normalised_error(out[0][q], out[1][q]), 1e-10) << names[q] << ", seed " << seed;
    }
    // Some channels clamp at 0 (and pass no gradient), most do not.
    size_t clamped = 0;
    for (size_t k = 0; k < out[1][0].size(); ++k) clamped += out[1][0][k] == 0.0f;
    EXPECT_GT(clamped, out[1][0].size() / 20) << "seed " << seed;
    EXPECT_LT(clamped, out[1][0].size() / 2) << "seed " << seed;
    for (size_t k = 0; k < out[1][0].size(); ++k)
      if (out[1][0][k] == 0.0f) EXPECT_EQ(out[1][1][k], 0.0f) << "a clamped channel passed a gradient";
    // The direction's part moved d_means.
    EXPECT_GT(normalised_error(out[1][3], dm0), 1e-6);
  }
}

// L = Σ w·colour: its gradient with respect to base, sh1 and the means against central differences in double, on
// channels away from the clamp.
TEST(SplatSh, ReferenceBackwardMatchesCentralDifferences) {
  ShInputs s = sh_inputs(60, 5, 0.5);
  const std::vector<float> wf = random_vector(3 * s.n, 6);
  const std::vector<double> w(wf.begin(), wf.end());
  const std::vector<double> c0 = sh_forward(s);
  size_t near_clamp = 0;
  // Channels near the clamp are moved away from it (the derivative is not defined there): clamped ones further
  // below 0, those within 0.05 above it further up.
  for (uint32_t i = 0; i < s.n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double v = c0[3 * i + c];
      if (v == 0) s.base[3 * i + c] -= 0.1, ++near_clamp;
      else if (v < 0.05) s.base[3 * i + c] += 0.1, ++near_clamp;
    }
  auto loss = [&] {
    const std::vector<double> col = sh_forward(s);
    double l = 0;
    for (size_t k = 0; k < col.size(); ++k) l += w[k] * col[k];
    return l;
  };
  std::vector<double> d_base(3 * s.n), d_sh1(9 * s.n), d_means(3 * s.n, 0.0);
  ref::splat_sh_colour_backward<double>(s.op, s.means.data(), s.base.data(), s.sh1.data(), w.data(), d_base.data(),
                                        d_sh1.data(), d_means.data());
  size_t clamped = 0;
  for (double v : sh_forward(s)) clamped += v == 0;
  EXPECT_GT(clamped, 0u) << "no channel clamped: the clamp's zero gradient is not tested";
  auto check = [&](std::vector<double>& param, const std::vector<double>& grad, const char* name) {
    double worst = 0, scale = 0;
    for (double g : grad) scale = std::max(scale, std::abs(g));
    for (size_t k = 0; k < param.size(); ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(param[k])), keep = param[k];
      param[k] = keep + h;
      const double lp = loss();
      param[k] = keep - h;
      const double lm = loss();
      param[k] = keep;
      worst = std::max(worst, std::abs((lp - lm) / (2 * h) - grad[k]));
    }
    EXPECT_LE(worst, 1e-7 * scale) << name << " (largest gradient " << scale << ")";
    EXPECT_GT(scale, 0.0) << name;
  };
  check(s.base, d_base, "base");
  check(s.sh1, d_sh1, "sh1");
  check(s.means, d_means, "means");
  RecordProperty("moved_off_clamp", std::to_string(near_clamp));
}

// Gaussians with sh1 = 0 render exactly the RGB render (the stage adds 0 and clamps nothing in [0, 1]).
TEST(SplatSh, ZeroCoefficientsRenderTheRgbImage) {
  const auto s = splat_scene(800, 4, splat_camera(96, 80, 90.0), 4.0, 1.5, 6.0, 0.2, 0.9);
  for (auto& be : both_backends()) {
    splat::GaussiansWorld g = upload(*be, s);
    const std::vector<float> rgb = be->read(splat::render(*be, s.camera, g).image);
    g.sh1 = be->tensor(std::vector<float>(9 * s.n, 0.0f));
    const std::vector<float> sh = be->read(splat::render(*be, s.camera, g).image);
    ASSERT_EQ(rgb.size(), sh.size());
    EXPECT_EQ(std::memcmp(rgb.data(), sh.data(), rgb.size() * sizeof(float)), 0) << be->name();
  }
}

// The render with sh1 and its backward (through splat_sh_colour_backward into sh1, the base colour and the means):
// vk three times gives the same bytes, and agrees with ref.
TEST(SplatSh, RenderAndBackwardAreBitwiseDeterministicAndMatchReference) {
  const auto s = splat_scene(1500, 9, splat_camera(128, 96, 110.0), 4.0, 1.5, 6.0, 0.2, 0.9);
  const std::vector<float> sh1 = random_vector(9 * s.n, 10, -0.4f, 0.4f);
  const std::vector<float> d_image = random_vector(3 * 128 * 96, 11);
  auto run = [&](Backend& be) {
    splat::GaussiansWorld g = upload(be, s);
    g.sh1 = be.tensor(sh1);
    const splat::RenderOutput out = splat::render(be, s.camera, g);
    const splat::GaussianGrads gg = splat::render_backward(be, s.camera, g, {}, out, be.tensor(d_image));
    return std::vector<std::vector<float>>{be.read(out.image), be.read(gg.means), be.read(gg.covs),
                                           be.read(gg.opacity), be.read(gg.colour), be.read(gg.sh1)};
  };
  auto vk = vk_backend();
  const auto a = run(*vk), b = run(*vk), c = run(*vk);
  const auto r = run(*ref_backend());
  const char* names[] = {"image", "means", "covs", "opacity", "colour", "sh1"};
  for (size_t q = 0; q < a.size(); ++q) {
    ASSERT_EQ(a[q].size(), b[q].size());
    EXPECT_EQ(std::memcmp(a[q].data(), b[q].data(), a[q].size() * 4), 0) << names[q] << ": run 2 differs";
    EXPECT_EQ(std::memcmp(a[q].data(), c[q].data(), a[q].size() * 4), 0) << names[q] << ": run 3 differs";
    EXPECT_LE(normalised_error(a[q], r[q]), 1e-8) << names[q];
    double norm = 0;
    for (float v : r[q]) norm += double(v) * v;
    EXPECT_GT(norm, 0.0) << names[q];
  }
}

// The same Gaussian seen from two sides: the colour follows 3DGS's basis (−C1 y, C1 z, −C1 x) of the direction
// from the camera centre (splat::camera_centre) to the mean.
TEST(SplatSh, ColourFollowsTheViewDirection) {
  splat::PinholeCamera cam = splat_camera(64, 48, 60.0);
  const std::array<double, 3> C = splat::camera_centre(cam);
  // x_c = R X + t = 0 at X = C.
  for (int r = 0; r < 3; ++r) {
    double x = cam.t[r];
    for (int k = 0; k < 3; ++k) x += cam.R[3 * r + k] * C[k];
    EXPECT_NEAR(x, 0.0, 1e-12);
  }
  auto be = vk_backend();
  const double X[2][3] = {{C[0] + 100, C[1], C[2]}, {C[0], C[1] - 100, C[2]}};  // along +x, along −y
  std::vector<float> means, base, sh1;
  for (const auto& x : X) {
    means.insert(means.end(), {float(x[0]), float(x[1]), float(x[2])});
    base.insert(base.end(), {0.5f, 0.5f, 0.5f});
    sh1.insert(sh1.end(), {0.1f, 0.2f, 0.3f, 0.0f, 0.0f, 0.0f, -0.4f, 0.0f, 0.4f});  // r: (y, z, x) terms; b: y and x
  }
  SplatShColourOp op{2, {C[0], C[1], C[2]}};
  Tensor colour = be->tensor(6);
  be->splat_sh_colour(op, be->tensor(means), be->tensor(base), be->tensor(sh1), colour);
  const std::vector<float> c = be->read(colour);
  const double C1 = kSplatShC1;
  EXPECT_NEAR(c[0], 0.5 - C1 * 0.3, 2e-6);  // u = +x: red's x term
  EXPECT_NEAR(c[1], 0.5, 2e-6);
  EXPECT_NEAR(c[2], std::max(0.0, 0.5 - C1 * 0.4), 2e-6);
  EXPECT_NEAR(c[3], 0.5 + C1 * 0.1, 2e-6);  // u = −y: red's y term
  EXPECT_NEAR(c[4], 0.5, 2e-6);
  EXPECT_NEAR(c[5], 0.5 - C1 * 0.4, 2e-6);
}

TEST(SplatSh, BadInputNamesTheOperand) {
  auto be = ref_backend();
  const Tensor m = be->tensor(30), b = be->tensor(30), s = be->tensor(89);
  Tensor c = be->tensor(30);
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no std::invalid_argument");
  };
  EXPECT_NE(message([&] { be->splat_sh_colour({10, {0, 0, 0}}, m, b, s, c); }).find("sh1"), std::string::npos);
  SplatShColourOp bad{10, {0, std::nan(""), 0}};
  const Tensor s9 = be->tensor(90);
  EXPECT_NE(message([&] { be->splat_sh_colour(bad, m, b, s9, c); }).find("camera centre"), std::string::npos);
  Tensor db = be->tensor(30), ds = be->tensor(90), dm = be->tensor(29);
  EXPECT_NE(message([&] { be->splat_sh_colour_backward({10, {0, 0, 0}}, m, b, s9, c, db, ds, dm); }).find("d_means"),
            std::string::npos);
  const auto scene = splat_scene(10, 1, splat_camera(64, 48, 60.0));
  splat::GaussiansWorld g = upload(*be, scene);
  g.sh1 = be->tensor(89);
  EXPECT_NE(message([&] { splat::render(*be, scene.camera, g); }).find("sh1"), std::string::npos);
}

}  // namespace
