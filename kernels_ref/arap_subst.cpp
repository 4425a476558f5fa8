#include "kernels_ref/arap_subst.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <map>
#include <stdexcept>
#include <string>

namespace ratbody::ref {

ArapSubstBlocks arap_subst_blocks(uint32_t rows, const uint32_t* rw, const uint32_t* ew, uint32_t x_rows,
                                  uint32_t rows_per_block) {
  if (rows_per_block < 1 || rows_per_block > kSubstBlock)
    throw std::invalid_argument("arap_subst_blocks: rows_per_block must be in [1, " + std::to_string(kSubstBlock) + "]");
  // The row that writes each row of x, if any.
  constexpr uint32_t kNone = ~0u;
  std::vector<uint32_t> writer(x_rows, kNone);
  for (uint32_t r = 0; r < rows; ++r) {
    const uint32_t out = rw[4 * r + 2];
    if (out >= x_rows) throw std::invalid_argument("arap_subst_blocks: row " + std::to_string(r) + " writes past x");
    if (writer[out] != kNone)
      throw std::invalid_argument("arap_subst_blocks: rows " + std::to_string(writer[out]) + " and " + std::to_string(r) +
                                  " write the same row of x");
    writer[out] = r;
  }
  ArapSubstBlocks out;
  uint32_t e = 0;
  for (uint32_t r0 = 0; r0 < rows; r0 += rows_per_block) {
    const uint32_t count = std::min(rows_per_block, rows - r0);
    // Union columns keyed by (writer row, or kNone then the column) so sums run in walk order (columns no row writes last).
    std::map<std::pair<uint32_t, uint32_t>, std::array<float, kSubstBlock>> uni;
    float intra[kSubstBlock][kSubstBlock] = {};
    for (uint32_t i = 0; i < count; ++i) {
      const uint32_t r = r0 + i;
      for (; e < rw[4 * r]; ++e) {
        const float v = std::bit_cast<float>(ew[2 * e]);
        const uint32_t col = ew[2 * e + 1];
        if (col >= x_rows) throw std::invalid_argument("arap_subst_blocks: an entry of row " + std::to_string(r) + " reads past x");
        const uint32_t w = writer[col];
        if (w != kNone && w >= r)
          throw std::invalid_argument("arap_subst_blocks: row " + std::to_string(r) + " reads a row of x written later");
        if (w != kNone && w >= r0) {
          intra[i][w - r0] += v;
        } else {
          auto [it, fresh] = uni.try_emplace({w, w == kNone ? col : 0u});
          if (fresh) it->second.fill(0.0f);
          it->second[i] += v;
        }
      }
    }
    for (const auto& [key, vals] : uni) {
      for (float v : vals) out.entry_words.push_back(std::bit_cast<uint32_t>(v));
      const uint32_t col = key.first == kNone ? key.second : rw[4 * key.first + 2];
      out.entry_words.insert(out.entry_words.end(), {col, 0u, 0u, 0u});
    }
    std::array<uint32_t, kSubstBlockWords> b{};
    b[0] = out.entries();
    b[1] = count;
    for (uint32_t i = 0; i < count; ++i) {
      b[4 + i] = rw[4 * (r0 + i) + 1];
      b[8 + i] = rw[4 * (r0 + i) + 2];
      b[12 + i] = rw[4 * (r0 + i) + 3];
    }
    const float L[6] = {intra[1][0], intra[2][0], intra[2][1], intra[3][0], intra[3][1], intra[3][2]};
    for (int q = 0; q < 6; ++q) b[16 + q] = std::bit_cast<uint32_t>(L[q]);
    out.block_words.insert(out.block_words.end(), b.begin(), b.end());
    ++out.blocks;
  }
  return out;
}

void arap_subst_rows(uint32_t rows, uint32_t k, const uint32_t* row_words, const uint32_t* entry_words, const float* b,
                     float* x) {
  std::vector<float> acc(k);
  uint32_t e = 0;
  for (uint32_t r = 0; r < rows; ++r) {
    const uint32_t end = row_words[4 * r], in = row_words[4 * r + 1], out = row_words[4 * r + 2];
    const float inv_diag = std::bit_cast<float>(row_words[4 * r + 3]);
    std::fill(acc.begin(), acc.end(), 0.0f);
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

void arap_subst(uint32_t blocks, uint32_t k, const uint32_t* bw, const uint32_t* ew, const float* b, float* x) {
  constexpr uint32_t M = kSubstBlock;
  std::vector<float> acc(std::size_t(M) * k);
  uint32_t e = 0;
  for (uint32_t q = 0; q < blocks; ++q) {
    const uint32_t* w = bw + std::size_t(kSubstBlockWords) * q;
    std::fill(acc.begin(), acc.end(), 0.0f);
    for (; e < w[0]; ++e) {
      const uint32_t* en = ew + std::size_t(kSubstEntryWords) * e;
      const float* xr = x + std::size_t(en[4]) * k;
      for (uint32_t i = 0; i < M; ++i) {
        const float v = std::bit_cast<float>(en[i]);
        for (uint32_t c = 0; c < k; ++c) acc[i * k + c] += v * xr[c];
      }
    }
    const float L[M][M] = {{0, 0, 0, 0},
                           {std::bit_cast<float>(w[16]), 0, 0, 0},
                           {std::bit_cast<float>(w[17]), std::bit_cast<float>(w[18]), 0, 0},
                           {std::bit_cast<float>(w[19]), std::bit_cast<float>(w[20]), std::bit_cast<float>(w[21]), 0}};
    for (uint32_t i = 0; i < w[1]; ++i) {
      const float* bi = b + std::size_t(w[4 + i]) * k;
      float* xo = x + std::size_t(w[8 + i]) * k;
      const float inv_diag = std::bit_cast<float>(w[12 + i]);
      for (uint32_t c = 0; c < k; ++c) {
        float v = bi[c] - acc[i * k + c];
        for (uint32_t j = 0; j < i; ++j) v -= L[i][j] * x[std::size_t(w[8 + j]) * k + c];
        xo[c] = v * inv_diag;
      }
    }
  }
}

}  // namespace ratbody::ref
