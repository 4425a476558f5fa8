// CPU reference of shaders/gemm.comp: C[b] = alpha * op(A[b]) op(B[b]) + beta * C[b] (+ bias).
#pragma once
#include <span>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

// `op` must be resolved (GemmOp::resolved). Accumulates in double: this is the truth the shader is
// compared with, not a fast path.
void gemm(const GemmOp& op, std::span<const float> a, std::span<const float> b, std::span<float> c,
          std::span<const float> bias);

}  // namespace ratbody::ref
