// CPU references of shaders/layernorm.comp and shaders/layernorm_bwd.comp (formulas: ratbody::LayerNormOp).
// Templated on the scalar so that the tests can take finite differences in double.
#pragma once
#include <cmath>
#include <cstdint>
#include <span>

namespace ratbody::ref {

template <class T>
void layernorm(uint32_t rows, uint32_t cols, T eps, std::span<const T> x, std::span<const T> gamma,
               std::span<const T> beta, std::span<T> y, std::span<T> mean, std::span<T> rstd) {
  for (uint32_t r = 0; r < rows; ++r) {
    const T* xr = x.data() + size_t(r) * cols;
    double mu = 0, var = 0;
    for (uint32_t c = 0; c < cols; ++c) mu += xr[c];
    mu /= cols;
    for (uint32_t c = 0; c < cols; ++c) var += (xr[c] - mu) * (xr[c] - mu);
    var /= cols;
    const double rs = 1.0 / std::sqrt(var + double(eps));
    for (uint32_t c = 0; c < cols; ++c) y[size_t(r) * cols + c] = T((xr[c] - mu) * rs * gamma[c] + beta[c]);
    mean[r] = T(mu);
    rstd[r] = T(rs);
  }
}

template <class T>
void layernorm_backward(uint32_t rows, uint32_t cols, std::span<const T> x, std::span<const T> gamma,
                        std::span<const T> mean, std::span<const T> rstd, std::span<const T> dy, std::span<T> dx,
                        std::span<T> dgamma, std::span<T> dbeta) {
  for (uint32_t c = 0; c < cols; ++c) dgamma[c] = dbeta[c] = T(0);
  for (uint32_t r = 0; r < rows; ++r) {
    const size_t o = size_t(r) * cols;
    double mg = 0, mgx = 0;
    for (uint32_t c = 0; c < cols; ++c) {
      const double xhat = (x[o + c] - double(mean[r])) * rstd[r], g = double(dy[o + c]) * gamma[c];
      mg += g;
      mgx += g * xhat;
    }
    mg /= cols;
    mgx /= cols;
    for (uint32_t c = 0; c < cols; ++c) {
      const double xhat = (x[o + c] - double(mean[r])) * rstd[r], g = double(dy[o + c]) * gamma[c];
      dx[o + c] = T(rstd[r] * (g - mg - xhat * mgx));
    }
  }
  // Parameter gradients: sums over rows, in row order.
  for (uint32_t c = 0; c < cols; ++c) {
    double dg = 0, db = 0;
    for (uint32_t r = 0; r < rows; ++r) {
      const size_t i = size_t(r) * cols + c;
      dg += double(dy[i]) * ((x[i] - double(mean[r])) * rstd[r]);
      db += dy[i];
    }
    dgamma[c] = T(dg);
    dbeta[c] = T(db);
  }
}

}  // namespace ratbody::ref
