// splat_ssim: the loss 0.8·L1 + 0.2·(1 − SSIM) and its gradient, the kernels (splat_ssim_blur: the separable
// Gaussian window, splat_ssim: the per-pixel SSIM and L1, splat_ssim_grad: the gradient) against kernels_ref/splat_ssim.hpp
// (NaN-poisoned gradient), the reference's gradient against central differences in double, SSIM of an image with
// itself is 1, reproducible bytes, and bad sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "kernels_ref/splat_ssim.hpp"
#include "ratbody/check.hpp"
#include "ratbody/splat/rasterize.hpp"
#include "support/vk_fixture.hpp"

using namespace ratbody;
using namespace ratbody::test;

namespace {

std::vector<float> smooth_image(uint32_t w, uint32_t h, uint64_t seed) {
  std::vector<float> noise = random_vector(3 * size_t(w) * h, seed, 0.0f, 1.0f);
  std::vector<float> img(noise.size());
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        img[3 * (size_t(y) * w + x) + c] =
            0.5f + 0.3f * std::sin(0.1f * x + 0.7f * c + seed) * std::cos(0.13f * y) + 0.2f * (noise[3 * (size_t(y) * w + x) + c] - 0.5f);
  return img;
}

TEST(SplatSsim, VkMatchesReference) {
  for (auto [w, h] : {std::pair{97u, 61u}, std::pair{640u, 480u}, std::pair{7u, 5u}}) {
    const auto x = smooth_image(w, h, 1), y = smooth_image(w, h, 2);
    std::vector<float> sums[2], grad[2];
    int k = 0;
    for (auto& be : both_backends()) {
      Tensor a = be->tensor(x), b = be->tensor(y), s = be->tensor(2), d = be->tensor(x.size());
      be->fill(d, std::numeric_limits<float>::quiet_NaN());
      be->fill(s, std::numeric_limits<float>::quiet_NaN());
      be->splat_ssim({w, h, 0.8f}, a, b, s, &d);
      sums[k] = be->read(s), grad[k] = be->read(d);
      ++k;
    }
    size_t nan = 0;
    for (float v : grad[0]) nan += std::isnan(v);
    EXPECT_EQ(nan, 0u);
    EXPECT_NEAR(sums[0][0], sums[1][0], 1e-5 * sums[1][0]) << w << "x" << h;
    EXPECT_NEAR(sums[0][1], sums[1][1], 1e-5 * std::abs(sums[1][1])) << w << "x" << h;
    EXPECT_LE(normalised_error(grad[0], grad[1]), 1e-9) << w << "x" << h;
  }
}

TEST(SplatSsim, ReferenceGradientMatchesCentralDifferences) {
  const uint32_t w = 23, h = 17;
  const auto xf = smooth_image(w, h, 3), yf = smooth_image(w, h, 4);
  std::vector<double> x(xf.begin(), xf.end()), y(yf.begin(), yf.end()), d(x.size());
  const SplatSsimOp op{w, h, 0.8f};
  double sums[2];
  ref::splat_ssim<double>(op, x.data(), y.data(), sums, d.data());
  const double N = 3.0 * w * h;
  auto loss = [&]() {
    double s[2];
    ref::splat_ssim<double>(op, x.data(), y.data(), s, nullptr);
    return 0.8 * s[0] / N + 0.2 * (1 - s[1] / N);
  };
  double worst = 0, scale = 0;
  for (double v : d) scale = std::max(scale, std::abs(v));
  size_t checked = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    const double keep = x[k], hh = 1e-6;
    if (std::abs(x[k] - y[k]) < 10 * hh) continue;  // |x − y| has its kink there
    ++checked;
    x[k] = keep + hh;
    const double lp = loss();
    x[k] = keep - hh;
    const double lm = loss();
    x[k] = keep;
    worst = std::max(worst, std::abs((lp - lm) / (2 * hh) - d[k]));
  }
  EXPECT_GT(checked, x.size() - 5);
  EXPECT_LE(worst, 1e-6 * scale) << "largest gradient " << scale;
}

TEST(SplatSsim, IdenticalImagesAndReproducibleBytes) {
  const auto x = smooth_image(80, 60, 5), y = smooth_image(80, 60, 6);
  for (auto& be : both_backends()) {
    const auto l = splat::ssim_loss(*be, 80, 60, be->tensor(x), be->tensor(x));
    EXPECT_NEAR(l.ssim, 1.0, 1e-5) << be->name();
    EXPECT_NEAR(l.value, 0.0, 1e-5) << be->name();
  }
  std::vector<float> first;
  for (int run = 0; run < 3; ++run) {
    auto vk = vk_backend();
    const auto l = splat::ssim_loss(*vk, 80, 60, vk->tensor(x), vk->tensor(y));
    auto g = vk->read(l.d_image);
    g.push_back(float(l.value));
    if (run == 0)
      first = g;
    else
      ASSERT_EQ(0, std::memcmp(first.data(), g.data(), g.size() * 4)) << "run " << run;
  }
}

TEST(SplatSsim, BadSizesNameTheOperand) {
  auto be = ref_backend();
  Tensor a = be->tensor(3 * 8 * 8), b = be->tensor(3 * 8 * 7), s = be->tensor(2), d = be->tensor(3 * 8 * 8);
  try {
    be->splat_ssim({8, 8, 0.8f}, a, b, s, &d);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("target"), std::string::npos) << e.what();
  }
  try {
    be->splat_ssim({0, 8, 0.8f}, a, a, s, &d);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("width"), std::string::npos) << e.what();
  }
}

}  // namespace
