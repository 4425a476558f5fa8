// CPU reference of shaders/positional_encoding.comp: the sinusoidal positional features of RatBodyFormer
// (docs/model.md, "Positional features"; the model's double definition is src/model/positional_encoding.cpp)
// into columns of a strided destination (ratbody::PositionalEncodingOp). Forward only: φ̂ are constants.
//
// a = 2^l φ̂ (exact), reduced to r = a − 2 roundEven(a / 2) ∈ [−1, 1] (exact: sin and cos have period 2 in a),
// then sin(π r), cos(π r) in float with π rounded to float.
#pragma once
#include <cstdint>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

void positional_encoding(const PositionalEncodingOp& op, const float* coords, float* dst);

}  // namespace ratbody::ref
