#include "kernels_ref/arap_subst.hpp"

#include <bit>
#include <cstddef>
#include <vector>

namespace ratbody::ref {

void arap_subst(uint32_t rows, uint32_t k, const uint32_t* row_words, const uint32_t* entry_words, const float* b,
                float* x) {
  std::vector<float> acc(k);
  uint32_t e = 0;
  for (uint32_t r = 0; r < rows; ++r) {
    const uint32_t end = row_words[4 * r], in = row_words[4 * r + 1], out = row_words[4 * r + 2];
    const float inv_diag = std::bit_cast<float>(row_words[4 * r + 3]);
    for (uint32_t c = 0; c < k; ++c) acc[c] = 0.0f;
    for (; e < end; ++e) {
      const float v = std::bit_cast<float>(entry_words[2 * e]);
      const float* xr = x + std::size_t(entry_words[2 * e + 1]) * k;
      for (uint32_t c = 0; c < k; ++c) acc[c] += v * xr[c];
    }
    const float* br = b + std::size_t(in) * k;
    float* xo = x + std::size_t(out) * k;
    for (uint32_t c = 0; c < k; ++c) xo[c] = (br[c] - acc[c]) * inv_diag;
  }
}

}  // namespace ratbody::ref
