// CPU references of shaders/reduce_rows.comp (a sum per column, over the rows) and
// shaders/reduce_cols.comp (a sum per row, over the columns). Row-major rows x cols input.
#pragma once
#include <cstdint>
#include <span>

namespace ratbody::ref {

void reduce_rows(uint32_t rows, uint32_t cols, std::span<const float> x, std::span<float> y);  // y[cols]
void reduce_cols(uint32_t rows, uint32_t cols, std::span<const float> x, std::span<float> y);  // y[rows]

}  // namespace ratbody::ref
