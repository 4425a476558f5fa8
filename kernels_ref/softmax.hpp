// CPU references of shaders/softmax.comp and shaders/softmax_bwd.comp (formulas: ratbody::SoftmaxOp).
// Rows are independent: blocks of rows run on the reference threads (kernels_ref/parallel.hpp).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "kernels_ref/parallel.hpp"
#include "kernels_ref/vmath.hpp"

namespace ratbody::ref {

// Runs row(r) for every r < rows, in blocks of about 16k elements per task.
template <class Row>
void for_rows(uint32_t rows, uint32_t cols, const Row& row) {
  const uint32_t per_task = std::max<uint32_t>(1, (1u << 14) / std::max<uint32_t>(cols, 1));
  parallel_for((rows + per_task - 1) / per_task, [&](size_t t) {
    const uint32_t r0 = uint32_t(t) * per_task, r1 = std::min(rows, r0 + per_task);
    for (uint32_t r = r0; r < r1; ++r) row(r);
  });
}

// keep: empty, or (rows / rows_per_mask) x cols flags (non-zero = kept).
template <class T>
void softmax(uint32_t rows, uint32_t cols, T scale, uint32_t rows_per_mask, std::span<const T> x,
             std::span<const T> keep, std::span<T> y) {
  for_rows(rows, cols, [&](uint32_t r) {
    thread_local std::vector<T> e;  // exp in T (float on the backend), sums in double
    e.resize(cols);
    const T* xr = x.data() + size_t(r) * cols;
    T* yr = y.data() + size_t(r) * cols;
    const T* k = keep.empty() ? nullptr : keep.data() + size_t(r / rows_per_mask) * cols;
    auto kept = [&](uint32_t c) { return !k || k[c] != T(0); };
    // max_c scale x_c, from the largest (scale >= 0) or smallest x: exact, as scaling is monotonic.
    // Eight running maxima (min) so that the loop vectorises.
    const bool up = scale >= T(0);
    T m[8];
    std::fill(m, m + 8, up ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::infinity());
    for (uint32_t c0 = 0; c0 < cols; c0 += 8)
      for (uint32_t l = 0; l < 8 && c0 + l < cols; ++l) {
        const uint32_t c = c0 + l;
        if (kept(c)) m[l] = up ? (xr[c] > m[l] ? xr[c] : m[l]) : (xr[c] < m[l] ? xr[c] : m[l]);
      }
    T ext = m[0];
    for (int l = 1; l < 8; ++l) ext = up ? std::max(ext, m[l]) : std::min(ext, m[l]);
    const double mx = std::isinf(ext) ? -std::numeric_limits<double>::infinity() : double(scale) * ext;
    for (uint32_t c = 0; c < cols; ++c) e[c] = kept(c) ? T(double(scale) * xr[c] - mx) : T(0);
    exp_n(e.data(), e.data(), cols);  // e = exp(scale x - max), each computed once
    // The sum in four interleaved partial sums (a fixed order), added pairwise.
    double part[4] = {0, 0, 0, 0};
    for (uint32_t c0 = 0; c0 < cols; c0 += 4)
      for (uint32_t l = 0; l < 4 && c0 + l < cols; ++l) part[l] += kept(c0 + l) ? double(e[c0 + l]) : 0.0;
    const double sum = (part[0] + part[1]) + (part[2] + part[3]);
    for (uint32_t c = 0; c < cols; ++c) yr[c] = !kept(c) || sum == 0 ? T(0) : T(double(e[c]) / sum);
  });
}

template <class T>
void softmax_backward(uint32_t rows, uint32_t cols, T scale, std::span<const T> y, std::span<const T> dy,
                      std::span<T> dx) {
  for_rows(rows, cols, [&](uint32_t r) {
    const size_t o = size_t(r) * cols;
    double dot = 0;
    for (uint32_t c = 0; c < cols; ++c) dot += double(dy[o + c]) * y[o + c];
    for (uint32_t c = 0; c < cols; ++c) dx[o + c] = T(double(scale) * y[o + c] * (dy[o + c] - dot));
  });
}

}  // namespace ratbody::ref
