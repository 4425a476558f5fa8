// CPU references of shaders/softmax.comp and shaders/softmax_bwd.comp (formulas: ratbody::SoftmaxOp).
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

namespace ratbody::ref {

// keep: empty, or (rows / rows_per_mask) x cols flags (non-zero = kept).
template <class T>
void softmax(uint32_t rows, uint32_t cols, T scale, uint32_t rows_per_mask, std::span<const T> x,
             std::span<const T> keep, std::span<T> y) {
  for (uint32_t r = 0; r < rows; ++r) {
    const size_t o = size_t(r) * cols;
    const T* k = keep.empty() ? nullptr : keep.data() + size_t(r / rows_per_mask) * cols;
    double mx = -std::numeric_limits<double>::infinity();
    for (uint32_t c = 0; c < cols; ++c)
      if (!k || k[c] != T(0)) mx = std::max(mx, double(scale) * x[o + c]);
    double sum = 0;
    for (uint32_t c = 0; c < cols; ++c)
      if (!k || k[c] != T(0)) sum += std::exp(double(scale) * x[o + c] - mx);
    for (uint32_t c = 0; c < cols; ++c)
      y[o + c] = (k && k[c] == T(0)) || sum == 0 ? T(0) : T(std::exp(double(scale) * x[o + c] - mx) / sum);
  }
}

template <class T>
void softmax_backward(uint32_t rows, uint32_t cols, T scale, std::span<const T> y, std::span<const T> dy,
                      std::span<T> dx) {
  for (uint32_t r = 0; r < rows; ++r) {
    const size_t o = size_t(r) * cols;
    double dot = 0;
    for (uint32_t c = 0; c < cols; ++c) dot += double(dy[o + c]) * y[o + c];
    for (uint32_t c = 0; c < cols; ++c) dx[o + c] = T(double(scale) * y[o + c] * (dy[o + c] - dot));
  }
}

}  // namespace ratbody::ref
