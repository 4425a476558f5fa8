// CPU references of the rasteriser's bookkeeping kernels (ratbody::SplatScanOp, SplatSortOp, SplatExpandOp,
// SplatTileRangesOp, SplatGatherOp): shaders/splat_scan.comp, splat_sort_count.comp + splat_sort_scatter.comp,
// splat_expand.comp, splat_tile_ranges.comp and splat_gather.comp. Plain loops; the sort is std::stable_sort.
#pragma once
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

// out[0] = 0, out[i + 1] = out[i] + in[index ? index[i] : i].
inline void splat_scan(const SplatScanOp& op, const uint32_t* in, const uint32_t* index, uint32_t* out) {
  uint32_t s = 0;
  out[0] = 0;
  for (uint32_t i = 0; i < op.n; ++i) out[i + 1] = s += in[index ? index[i] : i];
}

// Stable sort by key (values 0 … n − 1 when not given).
inline void splat_sort(const SplatSortOp& op, const uint32_t* keys, const uint32_t* values, uint32_t* keys_out,
                       uint32_t* values_out) {
  std::vector<uint32_t> order(op.n);
  std::iota(order.begin(), order.end(), 0u);
  const uint32_t mask = op.bits >= 32 ? 0xffffffffu : (1u << op.bits) - 1u;
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return (keys[a] & mask) < (keys[b] & mask); });
  for (uint32_t i = 0; i < op.n; ++i) {
    keys_out[i] = keys[order[i]];
    values_out[i] = values ? values[order[i]] : order[i];
  }
}

inline void splat_expand(const SplatExpandOp& op, const uint32_t* rect, const uint32_t* order, const uint32_t* offsets,
                         uint32_t* tile, uint32_t* gaussian) {
  for (uint32_t p = 0; p < op.n; ++p) {
    const uint32_t g = order[p];
    const uint32_t* r = rect + 4 * size_t(g);
    uint32_t e = offsets[p];
    for (uint32_t ty = r[1]; ty < r[3]; ++ty)
      for (uint32_t tx = r[0]; tx < r[2]; ++tx) {
        tile[e] = ty * op.tiles_x + tx;
        gaussian[e] = g;
        ++e;
      }
  }
}

inline void splat_tile_ranges(const SplatTileRangesOp& op, const uint32_t* sorted_tile, const uint32_t* sorted_value,
                              const uint32_t* gaussian, uint32_t* ranges, uint32_t* sorted_gaussian, uint32_t* slot_of) {
  std::fill(ranges, ranges + 2 * size_t(op.tiles), 0u);
  for (uint32_t s = 0; s < op.intersections; ++s) {
    const uint32_t t = sorted_tile[s];
    if (s == 0 || sorted_tile[s - 1] != t) ranges[2 * t] = s;
    if (s + 1 == op.intersections || sorted_tile[s + 1] != t) ranges[2 * t + 1] = s + 1;
    sorted_gaussian[s] = gaussian[sorted_value[s]];
    slot_of[sorted_value[s]] = s;
  }
}

// grad[order[p]] = Σ over e in [offsets[p], offsets[p + 1]) of slots[slot_of[e]], records of kSplatRecordFloats,
// summed in order of e.
template <class T>
void splat_gather(const SplatGatherOp& op, const uint32_t* order, const uint32_t* offsets, const uint32_t* slot_of,
                  const T* slots, T* grad) {
  for (uint32_t p = 0; p < op.n; ++p) {
    double s[kSplatRecordFloats] = {};
    for (uint32_t e = offsets[p]; e < offsets[p + 1]; ++e)
      for (uint32_t k = 0; k < kSplatRecordFloats; ++k) s[k] += double(slots[size_t(slot_of[e]) * kSplatRecordFloats + k]);
    for (uint32_t k = 0; k < kSplatRecordFloats; ++k) grad[size_t(order[p]) * kSplatRecordFloats + k] = T(s[k]);
  }
}

}  // namespace ratbody::ref
