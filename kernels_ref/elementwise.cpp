#include "kernels_ref/elementwise.hpp"

#include <cmath>

namespace ratbody::ref {

// GELU in its tanh form: gelu(x) = x/2 (1 + tanh(u)), u = sqrt(2/pi) (x + 0.044715 x^3).
double gelu(double x) {
  const double c = std::sqrt(2.0 / M_PI);
  return 0.5 * x * (1.0 + std::tanh(c * (x + 0.044715 * x * x * x)));
}

// d/dx: 1/2 (1 + tanh u) + x/2 (1 - tanh^2 u) u',  u' = sqrt(2/pi) (1 + 3 * 0.044715 x^2).
double gelu_grad(double x) {
  const double c = std::sqrt(2.0 / M_PI);
  const double t = std::tanh(c * (x + 0.044715 * x * x * x));
  return 0.5 * (1.0 + t) + 0.5 * x * (1.0 - t * t) * c * (1.0 + 3.0 * 0.044715 * x * x);
}

void elementwise(EwOp op, std::span<const float> a, std::span<const float> b, std::span<float> y, float alpha) {
  for (size_t i = 0; i < y.size(); ++i) {
    double x = a[i];
    double v = 0;
    switch (op) {
      case EwOp::add: v = x + double(alpha) * b[i]; break;
      case EwOp::mul: v = x * b[i]; break;
      case EwOp::scale: v = double(alpha) * x; break;
      case EwOp::relu: v = x > 0 ? x : 0; break;
      case EwOp::relu_bwd: v = x > 0 ? b[i] : 0; break;
      case EwOp::gelu: v = gelu(x); break;
      case EwOp::gelu_bwd: v = b[i] * gelu_grad(x); break;
    }
    y[i] = static_cast<float>(v);
  }
}

}  // namespace ratbody::ref
