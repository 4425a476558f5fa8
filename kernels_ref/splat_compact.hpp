// CPU reference of shaders/splat_compact.comp: densification's compaction of parameter rows by a scan
// (ratbody::SplatCompactOp). Plain loops over the 2n entries; a child's delta is added in double, whatever T stores.
#pragma once
#include <cstdint>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

// dst (rows_out × cols) from src (n × cols): entry j with flags[j] = 1 writes row offsets[j] from row j mod n
// (j ≥ n: a child, parent + delta or zeros). flags and offsets are trusted here (the ref backend checks them).
template <class T>
void splat_compact(const SplatCompactOp& op, const T* src, const uint32_t* flags, const uint32_t* offsets,
                   const T* delta, T* dst) {
  const uint64_t cols = op.cols;
  for (uint64_t j = 0; j < 2ull * op.n; ++j) {
    if (flags[j] == 0) continue;
    const bool child = j >= op.n;
    const uint64_t r = child ? j - op.n : j;
    T* out = dst + uint64_t(offsets[j]) * cols;
    const T* in = src + r * cols;
    for (uint64_t c = 0; c < cols; ++c) {
      if (child && op.zero_children) out[c] = T(0);
      else if (child && delta) out[c] = T(double(in[c]) + double(delta[r * cols + c]));
      else out[c] = in[c];
    }
  }
}

}  // namespace ratbody::ref
