// shaders/reduce_rows.comp and shaders/reduce_cols.comp against kernels_ref/reduce.cpp.
#include <gtest/gtest.h>

#include <cstring>

#include "support/kernel_harness.hpp"

using namespace ratbody;

namespace {
KernelCase reduce_case(ReduceAxis axis, uint32_t rows, uint32_t cols, uint64_t seed) {
  KernelCase kc;
  kc.inputs = {random_vector(size_t(rows) * cols, seed)};
  kc.output_size = axis == ReduceAxis::rows ? cols : rows;
  kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& y) { be.reduce_sum(axis, rows, cols, in[0], y); };
  return kc;
}
// Columns multiples of 4 take the vec4 path; 300000 rows need two passes of reduce_rows, rows of 70001
// and 140000 columns two passes of reduce_cols (an invocation loops at most 32768 times: limits.glsl).
const std::pair<uint32_t, uint32_t> kShapes[] = {{1, 1},     {5, 3},      {64, 128}, {1000, 37},
                                                 {1000, 36}, {300000, 3}, {3, 70001}, {20000, 128}, {2, 140000}};
}  // namespace

TEST(reduce_rows, matches_reference) {
  for (auto [r, c] : kShapes)
    ratbody::test::expect_matches_reference(reduce_case(ReduceAxis::rows, r, c, r + c), 1e-10,
                                            "reduce_rows " + std::to_string(r) + "x" + std::to_string(c));
}

TEST(reduce_cols, matches_reference) {
  for (auto [r, c] : kShapes)
    ratbody::test::expect_matches_reference(reduce_case(ReduceAxis::cols, r, c, r * 3 + c), 1e-10,
                                            "reduce_cols " + std::to_string(r) + "x" + std::to_string(c));
}

TEST(reduce_rows, bitwise_reproducible_across_runs) {
  for (ReduceAxis axis : {ReduceAxis::rows, ReduceAxis::cols})
    ratbody::test::expect_bitwise_reproducible(reduce_case(axis, 20000, 129, 9), "axis " + std::to_string(int(axis)));
}

TEST(reduce_cols, too_small_output_is_a_clear_error) {
  auto be = ratbody::test::vk_backend();
  Tensor x = be->tensor(12), y = be->tensor(2);
  EXPECT_THROW(be->reduce_sum(ReduceAxis::cols, 4, 3, x, y), std::invalid_argument);
}

TEST(reduce_rows, slices_at_unaligned_offsets) {
  for (size_t off : {size_t(0), size_t(3), size_t(8)}) {
    std::vector<std::vector<float>> outs;
    for (auto& be : ratbody::test::both_backends()) {
      Tensor x = be->tensor(random_vector(40 * 16 + 8, 4)), y = be->tensor(40);
      be->fill(y, 0.0f);
      Tensor ys = y.slice(off % 4, 16), yc = y.slice(20, 16);
      be->reduce_sum(ReduceAxis::rows, 40, 16, x.slice(off, 40 * 16), ys);
      be->reduce_sum(ReduceAxis::cols, 16, 40, x.slice(off, 40 * 16), yc);
      outs.push_back(be->read(y));
    }
    EXPECT_LE(normalised_error(outs[0], outs[1]), 1e-10) << "offset " << off;
  }
}
