// shaders/softmax.comp and shaders/softmax_bwd.comp against kernels_ref/softmax.hpp; the reference backward
// against central finite differences of the reference forward, in double.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kernels_ref/softmax.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

namespace {

std::vector<float> keep_flags(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<float> k(n);
  for (auto& v : k) v = rng() % 4 == 0 ? 0.0f : 1.0f;  // a quarter masked
  return k;
}

KernelCase softmax_case(uint32_t rows, uint32_t cols, uint32_t rows_per_mask, bool backward, uint64_t seed,
                        float range = 4) {
  KernelCase kc;
  const uint32_t groups = rows_per_mask ? rows / rows_per_mask : 1;
  kc.inputs = {random_vector(size_t(rows) * cols, seed, -range, range), keep_flags(size_t(groups) * cols, seed + 1),
               random_vector(size_t(rows) * cols, seed + 2)};
  if (rows_per_mask)  // one group with nothing kept: its rows must come out as zeros, not NaN
    for (uint32_t c = 0; c < cols; ++c) kc.inputs[1][c] = 0.0f;
  kc.output_size = size_t(rows) * cols;
  kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
    SoftmaxOp op{rows, cols, 0.7f, rows_per_mask ? rows_per_mask : 1};
    const Tensor* keep = rows_per_mask ? &in[1] : nullptr;
    if (!backward) return be.softmax(op, in[0], keep, out);
    Tensor y = be.tensor(size_t(rows) * cols);
    be.softmax(op, in[0], keep, y);
    be.softmax_backward(op, y, in[2], out);
  };
  return kc;
}

}  // namespace

TEST(softmax, matches_reference_with_and_without_mask) {
  for (auto [r, c, g] : {std::tuple<uint32_t, uint32_t, uint32_t>{1, 1, 0}, {13, 10, 0}, {64, 300, 0}, {32, 10, 4},
                         {24, 61, 8}})
    ratbody::test::expect_matches_reference(softmax_case(r, c, g, false, r + c + g), 1e-10,
                                            "softmax " + std::to_string(r) + "x" + std::to_string(c) + " mask " +
                                                std::to_string(g));
}

TEST(softmax, stable_for_large_logits) {
  auto out = ratbody::test::expect_matches_reference(softmax_case(16, 37, 0, false, 3, 1e4f), 1e-10, "large");
  for (float v : out) ASSERT_TRUE(std::isfinite(v));
}

TEST(softmax_bwd, matches_reference) {
  for (auto [r, c, g] : {std::tuple<uint32_t, uint32_t, uint32_t>{13, 10, 0}, {64, 300, 0}, {32, 10, 4}})
    ratbody::test::expect_matches_reference(softmax_case(r, c, g, true, r * c + g), 1e-9,
                                            "softmax_bwd " + std::to_string(r) + "x" + std::to_string(c));
}

TEST(softmax_bwd, reference_matches_finite_differences) {
  const uint32_t rows = 4, cols = 7;
  const double scale = 0.7;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-2, 2);
  std::vector<double> x(rows * cols), w(rows * cols), keep(2 * cols, 1.0);
  for (auto& e : x) e = u(rng);
  for (auto& e : w) e = u(rng);
  keep[3] = keep[cols + 5] = 0.0;  // masked entries: their gradient is 0
  auto loss = [&](const std::vector<double>& xx) {
    std::vector<double> y(rows * cols);
    ref::softmax<double>(rows, cols, scale, 2, xx, keep, y);
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += w[i] * y[i];
    return l;
  };
  std::vector<double> y(rows * cols), dx(rows * cols);
  ref::softmax<double>(rows, cols, scale, 2, x, keep, y);
  ref::softmax_backward<double>(rows, cols, scale, y, w, dx);
  for (size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-6, k = x[i];
    x[i] = k + h;
    const double lp = loss(x);
    x[i] = k - h;
    const double lm = loss(x);
    x[i] = k;
    EXPECT_NEAR(dx[i], (lp - lm) / (2 * h), 1e-8) << i;
  }
}

TEST(softmax, bad_mask_is_a_clear_error) {
  for (auto& be : ratbody::test::both_backends()) {
    Tensor x = be->tensor(30), k = be->tensor(10), y = be->tensor(30);
    EXPECT_THROW(be->softmax({3, 10, 1.0f, 2}, x, &k, y), std::invalid_argument);  // 2 does not divide 3
    EXPECT_THROW(be->softmax({3, 10, 1.0f, 1}, x, &k, y), std::invalid_argument);  // keep too small
  }
}

TEST(softmax, ref_float_matches_double_formula) {
  // The backend's reference runs exp in float on blocks of rows and threads; against the same formula in
  // double (softmax<double>) it must agree to float rounding: the exponent's argument is rounded to float
  // (relative error |arg| 2^-24 in exp, |arg| <= 2 * 0.7 * 8 here) and expf is within a few ulp.
  for (bool masked : {false, true}) {
    const uint32_t rows = 2000, cols = 157, per_mask = 8;
    const auto x = random_vector(size_t(rows) * cols, 21, -8, 8), keep = keep_flags(size_t(rows / per_mask) * cols, 22);
    auto be = ratbody::test::ref_backend();
    Tensor tx = be->tensor(x), tk = be->tensor(keep), ty = be->tensor(x.size());
    be->softmax({rows, cols, 0.7f, per_mask}, tx, masked ? &tk : nullptr, ty);
    const auto got = be->read(ty);
    const std::vector<double> xd(x.begin(), x.end()), kd(keep.begin(), keep.end());
    std::vector<double> want(x.size());
    ref::softmax<double>(rows, cols, 0.7, per_mask, xd, masked ? std::span<const double>(kd) : std::span<const double>{}, want);
    size_t bad = 0;
    for (size_t i = 0; i < want.size(); ++i) bad += !(std::abs(got[i] - want[i]) <= 2e-6 * want[i] + 1e-30);
    EXPECT_EQ(bad, 0u) << (masked ? "masked" : "unmasked");
  }
}
