#include "kernels_ref/reduce.hpp"

#include <algorithm>

#include "kernels_ref/parallel.hpp"

namespace ratbody::ref {

// Each column's sum runs over the rows in order; a task takes a block of columns and walks the rows once
// (row by row, so the reads are contiguous).
void reduce_rows(uint32_t rows, uint32_t cols, std::span<const float> x, std::span<float> y) {
  constexpr uint32_t kCols = 64;
  auto block = [&](size_t t) {
    const uint32_t c0 = uint32_t(t) * kCols, c1 = std::min(cols, c0 + kCols);
    double s[kCols] = {};
    for (uint32_t r = 0; r < rows; ++r) {
      const float* xr = x.data() + size_t(r) * cols;
      for (uint32_t c = c0; c < c1; ++c) s[c - c0] += xr[c];
    }
    for (uint32_t c = c0; c < c1; ++c) y[c] = static_cast<float>(s[c - c0]);
  };
  const size_t blocks = (cols + kCols - 1) / kCols;
  if (size_t(rows) * cols < (1u << 15))
    for (size_t t = 0; t < blocks; ++t) block(t);
  else
    parallel_for(blocks, block);
}

void reduce_cols(uint32_t rows, uint32_t cols, std::span<const float> x, std::span<float> y) {
  auto row = [&](size_t r) {
    double s = 0;
    for (uint32_t c = 0; c < cols; ++c) s += x[r * cols + c];
    y[r] = static_cast<float>(s);
  };
  if (size_t(rows) * cols < (1u << 15))
    for (size_t r = 0; r < rows; ++r) row(r);
  else
    parallel_for(rows, row);
}

}  // namespace ratbody::ref
