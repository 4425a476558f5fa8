// shaders/elementwise.comp against kernels_ref/elementwise.cpp, and the backward ops against finite
// differences of the forward ones.
#include <gtest/gtest.h>

#include <cmath>

#include "kernels_ref/elementwise.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

namespace {
KernelCase ew_case(EwOp op, size_t n, uint64_t seed, float alpha) {
  KernelCase kc;
  kc.inputs = {random_vector(n, seed, -5.0f, 5.0f), random_vector(n, seed + 1)};
  kc.output_size = n;
  kc.run = [op, alpha](Backend& be, std::vector<Tensor>& in, Tensor& y) {
    be.elementwise(op, in[0], is_binary(op) ? &in[1] : nullptr, y, alpha);
  };
  return kc;
}
}  // namespace

TEST(elementwise, every_op_matches_reference_at_three_sizes) {
  for (EwOp op : {EwOp::add, EwOp::mul, EwOp::scale, EwOp::relu, EwOp::relu_bwd, EwOp::gelu, EwOp::gelu_bwd})
    for (size_t n : {size_t(7), size_t(64), size_t(4099), size_t(100000)})  // 64, 100000: the vec4 path
      ratbody::test::expect_matches_reference(ew_case(op, n, n * 7 + uint64_t(op), -1.5f), 1e-10,
                                              to_string(op) + " n=" + std::to_string(n));
}

TEST(elementwise, in_place_is_allowed) {
  for (auto& be : ratbody::test::both_backends()) {
    auto x = random_vector(1000, 3);
    Tensor t = be->tensor(x);
    be->elementwise(EwOp::scale, t, nullptr, t, 2.0f);
    auto y = be->read(t);
    for (size_t i = 0; i < x.size(); ++i) ASSERT_FLOAT_EQ(y[i], 2.0f * x[i]) << be->name();
  }
}

TEST(elementwise, gelu_backward_matches_finite_differences) {
  // Central differences in double on the reference's scalar functions.
  for (double x = -6.0; x <= 6.0; x += 0.37) {
    const double h = 1e-5;
    const double fd = (ref::gelu(x + h) - ref::gelu(x - h)) / (2 * h);
    EXPECT_NEAR(ref::gelu_grad(x), fd, 1e-8) << "x = " << x;
  }
}

TEST(elementwise, relu_backward_matches_finite_differences) {
  auto be = ratbody::test::ref_backend();
  auto x = random_vector(257, 5, -3.0f, 3.0f), dy = random_vector(257, 6);
  Tensor tx = be->tensor(x), tdy = be->tensor(dy), g = be->tensor(x.size());
  be->elementwise(EwOp::relu_bwd, tx, &tdy, g);
  auto grad = be->read(g);
  for (size_t i = 0; i < x.size(); ++i) {
    if (std::abs(x[i]) < 1e-3) continue;  // the kink
    const double h = 1e-4;
    const double fd = (std::max(x[i] + h, 0.0) - std::max(x[i] - h, 0.0)) / (2 * h) * dy[i];
    EXPECT_NEAR(grad[i], fd, 1e-6);
  }
}

TEST(elementwise, size_mismatch_is_a_clear_error) {
  auto be = ratbody::test::vk_backend();
  Tensor a = be->tensor(10), b = be->tensor(9), y = be->tensor(10);
  EXPECT_THROW(be->elementwise(EwOp::add, a, &b, y), std::invalid_argument);
  EXPECT_THROW(be->elementwise(EwOp::mul, a, nullptr, y), std::invalid_argument);
}

TEST(elementwise, slices_at_unaligned_offsets) {
  // Offsets that are and are not multiples of 4 select the vec4 and the scalar path.
  for (size_t off : {size_t(0), size_t(1), size_t(4), size_t(6)}) {
    std::vector<std::vector<float>> outs;
    for (auto& be : ratbody::test::both_backends()) {
      Tensor a = be->tensor(random_vector(300, 1, -3, 3)), b = be->tensor(random_vector(300, 2)), y = be->tensor(300);
      be->fill(y, 0.0f);
      Tensor ys = y.slice(off, 200), bs = b.slice(off, 200);
      be->elementwise(EwOp::gelu_bwd, a.slice(off, 200), &bs, ys);
      outs.push_back(be->read(y));
    }
    EXPECT_LE(normalised_error(outs[0], outs[1]), 1e-10) << "offset " << off;
  }
}

TEST(elementwise, ref_gelu_matches_scalar_functions) {
  // The reference runs GELU in blocks through a vectorised tanh (at most 4 double ulp, not correctly
  // rounded) and in chunks on several threads; each element must still be its scalar formula (ref::gelu,
  // ref::gelu_grad in double) rounded to float: within one float ulp plus what 4 ulp of tanh can move the
  // result (|df/dtanh| 4 2^-53; that term matters where 1 + tanh cancels, far out on the negative side).
  auto be = ratbody::test::ref_backend();
  const size_t n = 100003;  // several chunks and a ragged tail
  auto x = random_vector(n, 8, -6.0f, 6.0f), dy = random_vector(n, 9);
  Tensor tx = be->tensor(x), tdy = be->tensor(dy), y = be->tensor(n), g = be->tensor(n);
  be->elementwise(EwOp::gelu, tx, nullptr, y);
  be->elementwise(EwOp::gelu_bwd, tx, &tdy, g);
  const auto yv = be->read(y), gv = be->read(g);
  auto ulp = [](float v) { return std::max(std::nextafter(v, INFINITY) - v, v - std::nextafter(v, -INFINITY)); };
  const double t_err = 4 * std::ldexp(1.0, -53), c = std::sqrt(2 / M_PI);
  size_t bad = 0;
  for (size_t i = 0; i < n; ++i) {
    const double xi = x[i], t = std::tanh(c * (xi + 0.044715 * xi * xi * xi));
    const double dy_dt = 0.5 * std::abs(xi), dg_dt = 0.5 + std::abs(xi * t) * c * (1 + 3 * 0.044715 * xi * xi);
    const float want_y = float(ref::gelu(xi)), want_g = float(dy[i] * ref::gelu_grad(xi));
    bad += !(std::abs(yv[i] - want_y) <= ulp(want_y) + dy_dt * t_err);
    bad += !(std::abs(gv[i] - want_g) <= ulp(want_g) + std::abs(dy[i]) * dg_dt * t_err);
  }
  EXPECT_EQ(bad, 0u);
}
