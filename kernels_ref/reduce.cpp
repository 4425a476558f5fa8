#include "kernels_ref/reduce.hpp"

namespace ratbody::ref {

void reduce_rows(uint32_t rows, uint32_t cols, std::span<const float> x, std::span<float> y) {
  for (uint32_t c = 0; c < cols; ++c) {
    double s = 0;
    for (uint32_t r = 0; r < rows; ++r) s += x[size_t(r) * cols + c];
    y[c] = static_cast<float>(s);
  }
}

void reduce_cols(uint32_t rows, uint32_t cols, std::span<const float> x, std::span<float> y) {
  for (uint32_t r = 0; r < rows; ++r) {
    double s = 0;
    for (uint32_t c = 0; c < cols; ++c) s += x[size_t(r) * cols + c];
    y[r] = static_cast<float>(s);
  }
}

}  // namespace ratbody::ref
