// shaders/adamw.comp against kernels_ref/adamw.hpp, over several steps, and the reference against a hand
// computed first step.
#include <gtest/gtest.h>

#include <cmath>

#include "kernels_ref/adamw.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

TEST(adamw, matches_reference_over_steps) {
  for (size_t n : {size_t(1), size_t(1000), size_t(70001)}) {
    KernelCase kc;
    kc.inputs = {random_vector(n, n), random_vector(n * 5, n + 1)};
    kc.output_size = 3 * n;  // param | m | v
    kc.run = [n](Backend& be, std::vector<Tensor>& in, Tensor& out) {
      Tensor p = out.slice(0, n), m = out.slice(n, n), v = out.slice(2 * n, n);
      be.copy(in[0], p);
      be.fill(m, 0.0f);
      be.fill(v, 0.0f);
      for (uint32_t step = 1; step <= 5; ++step) {
        AdamWOp op{.lr = 1e-2f, .weight_decay = 0.01f, .step = step};
        be.adamw(op, p, in[1].slice((step - 1) * n, n), m, v);
      }
    };
    ratbody::test::expect_matches_reference(kc, 1e-11, "adamw n=" + std::to_string(n));
  }
}

TEST(adamw, first_step_moves_by_lr_times_sign) {
  // With zero moments, step 1 gives m/(1-b1) = g and v/(1-b2) = g^2: p -= lr * g / (|g| + eps).
  std::vector<float> p = {1.0f, -2.0f, 0.5f}, g = {0.3f, -4.0f, 1e-3f}, m(3, 0.0f), v(3, 0.0f);
  ref::adamw({.lr = 0.1f, .eps = 1e-8f, .step = 1}, p, g, m, v);
  EXPECT_NEAR(p[0], 0.9f, 1e-6);
  EXPECT_NEAR(p[1], -1.9f, 1e-6);
  EXPECT_NEAR(p[2], 0.4f, 1e-4);
}

TEST(adamw, bad_arguments_are_clear_errors) {
  for (auto& be : ratbody::test::both_backends()) {
    Tensor p = be->tensor(4), g = be->tensor(3), m = be->tensor(4), v = be->tensor(4);
    EXPECT_THROW(be->adamw({}, p, g, m, v), std::invalid_argument);
    Tensor g4 = be->tensor(4);
    EXPECT_THROW(be->adamw({.step = 0}, p, g4, m, v), std::invalid_argument);
  }
}
