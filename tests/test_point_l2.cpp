// shaders/point_l2.comp against kernels_ref/point_l2.hpp; the reference gradient against central
// differences of the masked mean distance, in double.
#include <gtest/gtest.h>

#include <random>

#include "kernels_ref/point_l2.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

TEST(point_l2, matches_reference) {
  for (uint32_t n : {1u, 58u, 64u * 157u}) {
    KernelCase kc;
    std::vector<float> mask = random_vector(n, n + 2, 0.0f, 1.0f);
    for (auto& m : mask) m = m < 0.25f ? 0.0f : 1.0f;
    mask[0] = 1.0f;
    kc.inputs = {random_vector(3 * n, n, -100, 100), random_vector(3 * n, n + 1, -100, 100), mask};
    kc.output_size = 4 * n;
    kc.run = [n](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor dist = out.slice(0, n), grad = out.slice(n, 3 * n);
      be.point_l2({n, 0.5f}, in[0], in[1], in[2], dist, grad);
    };
    ratbody::test::expect_matches_reference(kc, 1e-11, "point_l2 n=" + std::to_string(n));
  }
}

TEST(point_l2, gradient_matches_central_differences) {
  const size_t n = 9;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-5, 5);
  std::vector<double> p(3 * n), t(3 * n), mask(n, 1.0), dist(n), grad(3 * n);
  for (auto& v : p) v = u(rng);
  for (auto& v : t) v = u(rng);
  mask[2] = mask[7] = 0.0;
  const double count = 7, scale = 1.0 / count;
  auto loss = [&] {
    std::vector<double> d(n), g(3 * n);
    ref::point_l2<double>(n, scale, p, t, mask, d, g);
    double s = 0;
    for (double v : d) s += v;
    return s / count;
  };
  ref::point_l2<double>(n, scale, p, t, mask, dist, grad);
  for (size_t i = 0; i < 3 * n; ++i) {
    const double h = 1e-6, k = p[i];
    p[i] = k + h;
    const double lp = loss();
    p[i] = k - h;
    const double lm = loss();
    p[i] = k;
    EXPECT_NEAR(grad[i], (lp - lm) / (2 * h), 1e-8) << i;
  }
  for (int c = 0; c < 3; ++c) EXPECT_EQ(grad[3 * 2 + c], 0.0);  // a masked point has no gradient
}

TEST(point_l2, zero_distance_has_zero_gradient_not_nan) {
  auto be = ratbody::test::vk_backend();
  std::vector<float> p = {1, 2, 3}, m = {1};
  Tensor tp = be->tensor(p), tt = be->tensor(p), tm = be->tensor(m), d = be->tensor(1), g = be->tensor(3);
  be->point_l2({1, 1.0f}, tp, tt, tm, d, g);
  auto gv = be->read(g);
  for (float v : gv) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(be->read(d)[0], 0.0f);
}
