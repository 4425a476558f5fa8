// shaders/layernorm.comp and shaders/layernorm_bwd.comp against kernels_ref/layernorm.hpp; the reference
// backward against central finite differences of the reference forward, in double.
#include <gtest/gtest.h>

#include <random>

#include "kernels_ref/layernorm.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

namespace {

// One output tensor holds y | mean | rstd (forward) or dx | dgamma | dbeta (backward), poisoned together.
KernelCase layernorm_case(uint32_t rows, uint32_t cols, bool backward, uint64_t seed) {
  KernelCase kc;
  kc.inputs = {random_vector(size_t(rows) * cols, seed, -3, 3), random_vector(cols, seed + 1, 0.5f, 1.5f),
               random_vector(cols, seed + 2), random_vector(size_t(rows) * cols, seed + 3)};
  const size_t n = size_t(rows) * cols;
  kc.output_size = backward ? n + 2 * cols : n + 2 * rows;
  kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
    LayerNormOp op{rows, cols, 1e-5f};
    if (!backward) {
      Tensor y = out.slice(0, n), mean = out.slice(n, rows), rstd = out.slice(n + rows, rows);
      be.layernorm(op, in[0], in[1], in[2], y, mean, rstd);
      return;
    }
    Tensor y = be.tensor(n), mean = be.tensor(rows), rstd = be.tensor(rows);
    be.layernorm(op, in[0], in[1], in[2], y, mean, rstd);
    Tensor dx = out.slice(0, n), dg = out.slice(n, cols), db = out.slice(n + cols, cols);
    be.layernorm_backward(op, in[0], in[1], mean, rstd, in[3], dx, dg, db);
  };
  return kc;
}

}  // namespace

TEST(layernorm, forward_matches_reference) {
  for (auto [r, c] : {std::pair<uint32_t, uint32_t>{1, 4}, {7, 5}, {300, 128}, {64, 36}, {9, 130}})
    ratbody::test::expect_matches_reference(layernorm_case(r, c, false, r + c), 1e-10,
                                            "layernorm " + std::to_string(r) + "x" + std::to_string(c));
}

TEST(layernorm_bwd, matches_reference) {
  for (auto [r, c] : {std::pair<uint32_t, uint32_t>{1, 4}, {7, 5}, {300, 128}, {64, 36}, {9, 130}})
    ratbody::test::expect_matches_reference(layernorm_case(r, c, true, r * c), 1e-9,
                                            "layernorm_bwd " + std::to_string(r) + "x" + std::to_string(c));
}

TEST(layernorm_bwd, reference_matches_finite_differences) {
  // L = sum w * y; dL/dx, dL/dgamma, dL/dbeta against central differences, all in double.
  const uint32_t rows = 3, cols = 6;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> x(rows * cols), g(cols), b(cols), w(rows * cols);
  for (auto* v : {&x, &g, &b, &w})
    for (auto& e : *v) e = u(rng);
  auto loss = [&](const std::vector<double>& xx, const std::vector<double>& gg, const std::vector<double>& bb) {
    std::vector<double> y(rows * cols), mean(rows), rstd(rows);
    ref::layernorm<double>(rows, cols, 1e-5, xx, gg, bb, y, mean, rstd);
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += w[i] * y[i];
    return l;
  };
  std::vector<double> y(rows * cols), mean(rows), rstd(rows), dx(rows * cols), dg(cols), db(cols);
  ref::layernorm<double>(rows, cols, 1e-5, x, g, b, y, mean, rstd);
  ref::layernorm_backward<double>(rows, cols, x, g, mean, rstd, w, dx, dg, db);
  const double h = 1e-6;
  auto fd = [&](std::vector<double>& v, size_t i) {
    const double keep = v[i];
    v[i] = keep + h;
    const double lp = loss(x, g, b);
    v[i] = keep - h;
    const double lm = loss(x, g, b);
    v[i] = keep;
    return (lp - lm) / (2 * h);
  };
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(dx[i], fd(x, i), 1e-7) << "dx " << i;
  for (size_t c = 0; c < cols; ++c) {
    EXPECT_NEAR(dg[c], fd(g, c), 1e-7) << "dgamma " << c;
    EXPECT_NEAR(db[c], fd(b, c), 1e-7) << "dbeta " << c;
  }
}

TEST(layernorm, bad_shapes_are_clear_errors) {
  for (auto& be : ratbody::test::both_backends()) {
    Tensor x = be->tensor(40), g = be->tensor(4), b = be->tensor(4), y = be->tensor(40), m = be->tensor(10), r = be->tensor(9);
    EXPECT_THROW(be->layernorm({10, 4}, x, g, b, y, m, r), std::invalid_argument);  // rstd too small
    EXPECT_THROW(be->layernorm({1, 10000}, x, g, b, y, m, m), std::invalid_argument);  // too many columns
  }
}
