#version 450
// Sparse substitution with many right-hand sides (the triangular solves of the ARAP global step), in the
// blocked form of kernels_ref/arap_subst.hpp (the reference, arap_subst): blocks of 4 rows, each listing
// the union of the columns its rows read from earlier blocks with 4 values, and the entries between its
// own rows apart. Each invocation walks the blocks in order for its columns (one vec4 of columns with VEC4,
// else one column; the parallelism is the number of right-hand sides): per union column one x load serves
// the 4 rows, and the rows of a block finish from registers.
//
// The walk is split into dispatches by "items" (limits.glsl counts every loop iteration): block q owns the
// items [end_{q−1} + q, end_q + q], one per union entry and one that finishes it. A dispatch walks, whole,
// the blocks whose first item lies in [t0, t1), found by bisection; the host keeps t1 − t0 at most
// kMaxLoopIterations, which leaves room for the last block's entries and the bisection.
#extension GL_EXT_control_flow_attributes : require
#include "limits.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC4 = false;
// With VEC4, each invocation owns TC consecutive vec4s of columns: one entry load serves TC x loads.
layout(constant_id = 2) const uint TC = 1;

layout(std430, binding = 0) readonly buffer BufBlocks { uvec4 blocks4[]; };  // 6 uvec4 per block
layout(std430, binding = 1) readonly buffer BufEnt { uvec4 ent4[]; };        // 2 uvec4 per union entry
layout(std430, binding = 2) readonly buffer BufB { vec4 b4[]; };
layout(std430, binding = 3) buffer BufX { vec4 x4[]; };

layout(push_constant) uniform Params {
  uint nblocks, k, off_blocks4, off_ent4, off_b, off_x;  // offsets: blocks, entries in uvec4s; b, x in floats
  uint t0, t1;       // the items of this dispatch
  uint groups;       // column groups: vec4s of columns with VEC4, else columns
} p;

// Globals: arrays sized by specialization constants are not passed to functions.
vec4 acc[4 * TC];  // acc[i·TC + t]: row i of the block, column group t
vec4 xr[4 * TC];   // the block's finished rows, for the rows after them

vec4 load_x(uint row, uint g) {
  if (VEC4) return x4[(p.off_x + row * p.k) / 4u + g];
  const uint i = p.off_x + row * p.k + g;
  return vec4(x4[i >> 2][i & 3u], 0.0, 0.0, 0.0);
}
vec4 load_b(uint row, uint g) {
  if (VEC4) return b4[(p.off_b + row * p.k) / 4u + g];
  const uint i = p.off_b + row * p.k + g;
  return vec4(b4[i >> 2][i & 3u], 0.0, 0.0, 0.0);
}
void store_x(uint row, uint g, vec4 v) {
  if (VEC4) {
    x4[(p.off_x + row * p.k) / 4u + g] = v;
  } else {
    const uint i = p.off_x + row * p.k + g;
    x4[i >> 2][i & 3u] = v.x;
  }
}
uint block_end(uint q) { return q == 0u ? 0u : blocks4[p.off_blocks4 + 6u * (q - 1u)].x; }

void main() {
  const uint g0 = gl_GlobalInvocationID.x * TC;  // first column group of this invocation
  if (g0 >= p.groups) return;
  // The first block q whose first item end_{q−1} + q is at least t0 (first items increase strictly with q).
  uint lo = 0u, hi = p.nblocks;
  while (lo < hi) {
    const uint mid = (lo + hi) / 2u;
    if (block_end(mid) + mid >= p.t0) hi = mid; else lo = mid + 1u;
  }
  uint e = block_end(lo);
  for (uint q = lo; q < p.nblocks && e + q < p.t1; ++q) {
    const uint o = p.off_blocks4 + 6u * q;
    const uvec4 head = blocks4[o], in_rows = blocks4[o + 1u], out_rows = blocks4[o + 2u];
    const vec4 inv_diag = uintBitsToFloat(blocks4[o + 3u]);
    const vec4 l0 = uintBitsToFloat(blocks4[o + 4u]);  // L10, L20, L21, L30
    const vec2 l1 = uintBitsToFloat(blocks4[o + 5u].xy);  // L31, L32
    [[unroll]] for (uint a = 0u; a < 4u * TC; ++a) acc[a] = vec4(0.0);
    for (; e < head.x; ++e) {
      const vec4 v = uintBitsToFloat(ent4[p.off_ent4 + 2u * e]);
      const uint col = ent4[p.off_ent4 + 2u * e + 1u].x;
      [[unroll]] for (uint t = 0u; t < TC; ++t)
        if (g0 + t < p.groups) {
          const vec4 xv = load_x(col, g0 + t);
          acc[t] += v.x * xv;
          acc[TC + t] += v.y * xv;
          acc[2u * TC + t] += v.z * xv;
          acc[3u * TC + t] += v.w * xv;
        }
    }
    // The rows in order; row i subtracts the block's earlier rows j < i (L_ij) from registers.
    const float L[6] = float[6](l0.x, l0.y, l0.z, l0.w, l1.x, l1.y);
    [[unroll]] for (uint i = 0u; i < 4u; ++i)
      if (i < head.y) {
        [[unroll]] for (uint t = 0u; t < TC; ++t)
          if (g0 + t < p.groups) {
            vec4 v = load_b(in_rows[i], g0 + t) - acc[i * TC + t];
            [[unroll]] for (uint j = 0u; j < i; ++j) v -= L[i * (i - 1u) / 2u + j] * xr[j * TC + t];
            v *= inv_diag[i];
            xr[i * TC + t] = v;
            store_x(out_rows[i], g0 + t, v);
          }
      }
  }
}
