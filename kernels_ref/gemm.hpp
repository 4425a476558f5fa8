// CPU reference of shaders/gemm.comp: C[b] = alpha * op(A[b]) op(B[b]) + beta * C[b] (+ bias).
#pragma once
#include <span>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

// `op` must be resolved (GemmOp::resolved). Blocked and threaded (gemm.cpp says how): float sums over at
// most 512 k-steps, longer sums in double, alpha/beta/bias in double; the same bytes whatever the thread
// count. tests/test_gemm.cpp checks it against the plain triple loop in double.
void gemm(const GemmOp& op, std::span<const float> a, std::span<const float> b, std::span<float> c,
          std::span<const float> bias);

}  // namespace ratbody::ref
