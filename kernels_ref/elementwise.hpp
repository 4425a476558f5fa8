// CPU reference of shaders/elementwise.comp: y = f(a[, b]) element by element (see EwOp).
#pragma once
#include <span>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

void elementwise(EwOp op, std::span<const float> a, std::span<const float> b, std::span<float> y, float alpha);

// The scalar functions, in double, shared with the tests' finite-difference checks.
double gelu(double x);
double gelu_grad(double x);  // d gelu / dx

}  // namespace ratbody::ref
