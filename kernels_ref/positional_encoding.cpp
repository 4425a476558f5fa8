#include "kernels_ref/positional_encoding.hpp"

#include <cmath>

namespace ratbody::ref {

void positional_encoding(const PositionalEncodingOp& op, const float* coords, float* dst) {
  const uint32_t E = op.coords;
  for (uint32_t r = 0; r < op.rows; ++r) {
    const float* phi = coords + size_t(r % op.tokens) * E;
    float* row = dst + size_t(r) * op.stride + op.column;
    for (uint32_t l = 0; l < op.frequencies; ++l)
      for (uint32_t i = 0; i < E; ++i) {
        const float a = std::ldexp(phi[i], int(l));
        const float red = a - 2.0f * std::nearbyint(0.5f * a);
        const float angle = 3.14159265358979323846f * red;
        row[2 * (l * E + i)] = std::sin(angle);
        row[2 * (l * E + i) + 1] = std::cos(angle);
      }
  }
}

}  // namespace ratbody::ref
