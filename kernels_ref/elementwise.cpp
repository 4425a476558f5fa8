#include "kernels_ref/elementwise.hpp"

#include <algorithm>
#include <cmath>

#include "kernels_ref/parallel.hpp"
#include "kernels_ref/vmath.hpp"

namespace ratbody::ref {
namespace {

const double kGeluC = std::sqrt(2.0 / M_PI);

// u = sqrt(2/pi) (x + 0.044715 x^3), the argument of tanh in gelu.
double gelu_u(double x) { return kGeluC * (x + 0.044715 * x * x * x); }

// y[i] for i in [0, n), in double; the switch sits outside the loops so that they vectorise. GELU's tanh
// goes through tanh_n (vectorised) on a block at a time.
void run_block(EwOp op, const float* a, const float* b, float* y, size_t n, double alpha) {
  switch (op) {
    case EwOp::add:
      for (size_t i = 0; i < n; ++i) y[i] = static_cast<float>(double(a[i]) + alpha * b[i]);
      return;
    case EwOp::mul:
      for (size_t i = 0; i < n; ++i) y[i] = static_cast<float>(double(a[i]) * b[i]);
      return;
    case EwOp::scale:
      for (size_t i = 0; i < n; ++i) y[i] = static_cast<float>(alpha * a[i]);
      return;
    case EwOp::relu:
      for (size_t i = 0; i < n; ++i) y[i] = a[i] > 0 ? a[i] : 0.0f;
      return;
    case EwOp::relu_bwd:
      for (size_t i = 0; i < n; ++i) y[i] = a[i] > 0 ? b[i] : 0.0f;
      return;
    case EwOp::gelu:
    case EwOp::gelu_bwd: break;
  }
  constexpr size_t kBlock = 512;
  double t[kBlock];
  for (size_t i0 = 0; i0 < n; i0 += kBlock) {
    const size_t m = std::min(kBlock, n - i0);
    for (size_t i = 0; i < m; ++i) t[i] = gelu_u(a[i0 + i]);
    tanh_n(t, t, m);
    if (op == EwOp::gelu) {  // as gelu() below
      for (size_t i = 0; i < m; ++i) {
        const double x = a[i0 + i];
        y[i0 + i] = static_cast<float>(0.5 * x * (1.0 + t[i]));
      }
    } else {  // as gelu_grad() below, times dy
      for (size_t i = 0; i < m; ++i) {
        const double x = a[i0 + i];
        const double g = 0.5 * (1.0 + t[i]) + 0.5 * x * (1.0 - t[i] * t[i]) * kGeluC * (1.0 + 3.0 * 0.044715 * x * x);
        y[i0 + i] = static_cast<float>(b[i0 + i] * g);
      }
    }
  }
}

}  // namespace

// GELU in its tanh form: gelu(x) = x/2 (1 + tanh(u)), u = sqrt(2/pi) (x + 0.044715 x^3).
double gelu(double x) { return 0.5 * x * (1.0 + std::tanh(gelu_u(x))); }

// d/dx: 1/2 (1 + tanh u) + x/2 (1 - tanh^2 u) u',  u' = sqrt(2/pi) (1 + 3 * 0.044715 x^2).
double gelu_grad(double x) {
  const double t = std::tanh(gelu_u(x));
  return 0.5 * (1.0 + t) + 0.5 * x * (1.0 - t * t) * kGeluC * (1.0 + 3.0 * 0.044715 * x * x);
}

void elementwise(EwOp op, std::span<const float> a, std::span<const float> b, std::span<float> y, float alpha) {
  // Fixed chunks of y, one task each (y may alias a or b: each element reads its own inputs only).
  constexpr size_t kChunk = size_t(1) << 14;
  const size_t n = y.size(), chunks = (n + kChunk - 1) / kChunk;
  const float* bp = b.empty() ? nullptr : b.data();
  auto chunk = [&](size_t c) {
    const size_t i0 = c * kChunk;
    run_block(op, a.data() + i0, bp ? bp + i0 : nullptr, y.data() + i0, std::min(kChunk, n - i0), alpha);
  };
  parallel_for(chunks, chunk);
}

}  // namespace ratbody::ref
