// shaders/gemm.comp against kernels_ref/gemm.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "kernels_ref/gemm.hpp"
#include "kernels_ref/parallel.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;
using ratbody::test::expect_matches_reference;

namespace {

struct Shape {
  uint32_t M, N, K, batch;
  bool ta, tb, bias;
  float alpha, beta;
};

KernelCase gemm_case(const Shape& s, uint64_t seed) {
  GemmOp op{.M = s.M, .N = s.N, .K = s.K, .trans_a = s.ta, .trans_b = s.tb, .alpha = s.alpha, .beta = s.beta, .batch = s.batch};
  GemmOp r = op.resolved();
  KernelCase kc;
  kc.inputs = {random_vector(r.extent_a(), seed), random_vector(r.extent_b(), seed + 1), random_vector(s.N, seed + 2)};
  kc.output_size = r.extent_c();
  if (s.beta != 0) kc.output_init = random_vector(r.extent_c(), seed + 3);
  bool bias = s.bias;
  kc.run = [op, bias](Backend& be, std::vector<Tensor>& in, Tensor& c) { be.gemm(op, in[0], in[1], c, bias ? &in[2] : nullptr); };
  return kc;
}

std::string label(const Shape& s) {
  return std::to_string(s.M) + "x" + std::to_string(s.N) + "x" + std::to_string(s.K) + " batch " +
         std::to_string(s.batch) + (s.ta ? " At" : "") + (s.tb ? " Bt" : "") + (s.bias ? " bias" : "");
}

// The formula of GemmOp read literally: one double sum per element, in k order. `bound` gets the error
// allowed to a float sum of at most 512 terms: 512 u |alpha| sum_k |a_ik b_kj| + u |C_ij|, u = 2^-24.
std::vector<float> plain_gemm(const GemmOp& r, const std::vector<float>& a, const std::vector<float>& b,
                              std::vector<float> c, const std::vector<float>& bias, std::vector<double>& bound) {
  const double u = std::ldexp(1.0, -24);
  bound.assign(c.size(), 0.0);
  for (uint32_t s = 0; s < r.batch; ++s)
    for (uint32_t m = 0; m < r.M; ++m)
      for (uint32_t n = 0; n < r.N; ++n) {
        double sum = 0, abs_sum = 0;
        for (uint32_t k = 0; k < r.K; ++k) {
          const double p = double(a[s * r.stride_a + (r.trans_a ? size_t(k) * r.lda + m : size_t(m) * r.lda + k)]) *
                           b[s * r.stride_b + (r.trans_b ? size_t(n) * r.ldb + k : size_t(k) * r.ldb + n)];
          sum += p;
          abs_sum += std::abs(p);
        }
        const size_t i = s * r.stride_c + size_t(m) * r.ldc + n;
        double v = double(r.alpha) * sum;
        if (r.beta != 0.0f) v += double(r.beta) * c[i];
        if (!bias.empty()) v += bias[n];
        c[i] = float(v);
        bound[i] = 512 * u * std::abs(r.alpha) * abs_sum + u * std::abs(v);
      }
  return c;
}

}  // namespace

// The blocked, threaded reference (kernels_ref/gemm.cpp) against the plain double loop: register-tile and
// row/column-block edges, one and several k-blocks (K > 512), padded leading dimensions, batch strides.
// The blocked sums are float over at most 512 k-steps, so they agree to about float rounding, not bits.
TEST(gemm, ref_matches_plain_double_loop) {
  struct Case {
    GemmOp op;
    bool bias;
  };
  const Case cases[] = {
      {{.M = 1, .N = 1, .K = 1}, false},
      {{.M = 7, .N = 17, .K = 5, .alpha = 0.5f}, true},
      {{.M = 97, .N = 257, .K = 513, .trans_b = true}, true},  // two row blocks, two column blocks, two k-blocks
      {{.M = 157, .N = 16, .K = 157, .batch = 5}, false},     // attention P.V
      {{.M = 157, .N = 157, .K = 16, .trans_b = true, .batch = 3, .lda = 128, .ldb = 128, .ldc = 160,
        .stride_a = 157 * 128, .stride_b = 157 * 128, .stride_c = 157 * 160 + 3},
       false},
      {{.M = 128, .N = 67, .K = 2000, .trans_a = true, .beta = 1.0f}, false},  // a weight gradient, accumulated
      {{.M = 31, .N = 40, .K = 0, .beta = -0.5f}, true},                       // K = 0: beta C + bias
      {{.M = 13, .N = 6, .K = 1200, .trans_a = true, .trans_b = true, .alpha = -2.0f, .beta = 0.25f}, true},
  };
  uint64_t seed = 500;
  for (const Case& cs : cases) {
    const GemmOp r = cs.op.resolved();
    const auto a = random_vector(r.extent_a(), ++seed), b = random_vector(r.extent_b(), ++seed);
    const auto bias = cs.bias ? random_vector(r.N, ++seed) : std::vector<float>{};
    const auto c0 = random_vector(r.extent_c(), ++seed);
    std::vector<double> bound;
    const auto want = plain_gemm(r, a, b, c0, bias, bound);
    auto got = c0;
    ref::gemm(r, a, b, got, bias);
    const std::string what = std::to_string(r.M) + "x" + std::to_string(r.N) + "x" + std::to_string(r.K);
    size_t bad = 0;
    for (size_t i = 0; i < want.size(); ++i) bad += !(std::abs(double(got[i]) - want[i]) <= bound[i]);  // NaN is bad
    EXPECT_EQ(bad, 0u) << what;
    // Elements between the rows (ldc > N) and between the batch entries are left as they were.
    if (r.ldc > r.N) EXPECT_EQ(got[r.N], c0[r.N]) << what;
  }
}

// The same bytes whatever the thread count (each block of C is one task, computed the same way).
TEST(gemm, ref_same_bytes_serial_and_threaded) {
  const GemmOp r = GemmOp{.M = 300, .N = 300, .K = 700, .trans_b = true}.resolved();
  const auto a = random_vector(r.extent_a(), 1), b = random_vector(r.extent_b(), 2);
  std::vector<float> threaded(r.extent_c()), serial(r.extent_c());
  ref::gemm(r, a, b, threaded, {});
  // Tasks run from inside a parallel_for task run serially: the whole product on this thread.
  ref::parallel_for(2, [&](size_t i) {
    if (i == 0) ref::gemm(r, a, b, serial, {});
  });
  EXPECT_EQ(0, std::memcmp(threaded.data(), serial.data(), serial.size() * sizeof(float)));
}

TEST(gemm, matches_reference_on_many_shapes) {
  const Shape shapes[] = {
      {128, 128, 64, 1, false, false, false, 1, 0},   // tile multiples
      {1, 1, 1, 1, false, false, false, 1, 0},        // the smallest
      {37, 53, 19, 1, false, false, true, 0.5f, 0},   // nothing a multiple of a tile
      {65, 130, 129, 2, true, false, false, 1, 0.25f},
      {17, 9, 300, 3, false, true, true, -2, 1},
      {100, 7, 5, 1, true, true, false, 1, 0},
      {300, 128, 128, 4, false, false, true, 1, 0},   // the model's linear layers at a small batch
      // K a multiple of 4 (the vec4 path) with edge tiles in M and N, every transpose combination:
      {37, 53, 20, 1, false, false, true, 1, 0},
      {45, 61, 36, 2, true, false, false, 1, 0.5f},
      {29, 14, 8, 3, false, true, true, 1.5f, 0},
      {13, 6, 12, 1, true, true, false, 1, 0},
      {70, 1, 4, 1, true, false, false, 1, 0},
      // K beyond lavapipe's 65535-iteration loop limit (limits.glsl), on both paths:
      {3, 5, 70004, 1, false, false, false, 1, 0},
      {2, 3, 70001, 1, true, false, false, 1, 0},
  };
  uint64_t seed = 100;
  for (const Shape& s : shapes) expect_matches_reference(gemm_case(s, seed += 10), 1e-10, label(s));
}

TEST(gemm, beta_zero_never_reads_c) {
  // C starts as NaN (run_case poisons it); beta == 0 must not let it through.
  Shape s{20, 30, 10, 1, false, false, false, 1, 0};
  auto out = expect_matches_reference(gemm_case(s, 7), 1e-10, "beta 0");
  for (float v : out) ASSERT_FALSE(std::isnan(v));
}

TEST(gemm, bitwise_reproducible_across_runs) {
  ratbody::test::expect_bitwise_reproducible(gemm_case({4096, 128, 128, 1, false, false, true, 1, 0}, 11), "gemm");
}

TEST(gemm, slices_use_offsets) {
  // Operands that start inside larger tensors.
  auto vk = ratbody::test::vk_backend();
  auto ref = ratbody::test::ref_backend();
  GemmOp op{.M = 13, .N = 11, .K = 7};
  auto a = random_vector(200, 1), b = random_vector(200, 2);
  std::vector<std::vector<float>> outs;
  for (Backend* be : {vk.get(), ref.get()}) {
    Tensor ta = be->tensor(a), tb = be->tensor(b), tc = be->tensor(400);
    be->fill(tc, 0.0f);
    Tensor c = tc.slice(17, 13 * 11);
    be->gemm(op, ta.slice(5, 13 * 7), tb.slice(3, 7 * 11), c);
    outs.push_back(be->read(tc));
  }
  EXPECT_LE(normalised_error(outs[0], outs[1]), 1e-10);
  EXPECT_EQ(outs[0][16], 0.0f);           // before the slice: untouched
  EXPECT_EQ(outs[0][17 + 13 * 11], 0.0f);  // after it: untouched
}

TEST(gemm, bad_shapes_are_clear_errors) {
  for (auto& be : ratbody::test::both_backends()) {
    Tensor a = be->tensor(10), b = be->tensor(10), c = be->tensor(10);
    try {
      be->gemm({.M = 4, .N = 4, .K = 4}, a, b, c);
      FAIL() << "expected an error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("gemm: A holds 10 elements, needs 16"), std::string::npos) << e.what();
    }
    EXPECT_THROW(be->gemm({.M = 2, .N = 2, .K = 2, .lda = 1}, a, b, c), std::invalid_argument);
  }
  auto vk = ratbody::test::vk_backend();
  auto ref = ratbody::test::ref_backend();
  Tensor x = ref->tensor(16), y = vk->tensor(16), z = vk->tensor(16);
  EXPECT_THROW(vk->gemm({.M = 4, .N = 4, .K = 4}, x, y, z), std::invalid_argument);  // a tensor of another backend
}
