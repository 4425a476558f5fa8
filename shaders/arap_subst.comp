#version 450
// Sparse substitution with many right-hand sides (the triangular solves of the ARAP global step).
// Reference: kernels_ref/arap_subst.cpp. Row r of `rows` (uvec4: entry end, in row, out row, inv_diag bits)
// computes x[out][c] = (b[in][c] − Σ_e val_e x[col_e][c]) · inv_diag for this invocation's columns c (one
// vec4 of columns with VEC4, else one column). Each invocation walks the rows in order (a sequential
// solve per column group: the parallelism is the number of right-hand sides).
//
// The walk is split into dispatches of at most kMaxLoopIterations "items" (limits.glsl): row r owns items
// [end_{r−1} + r, end_r + r], one per entry and one that finishes the row, so rows without entries cost an
// item too. A dispatch finds the row of its first item by bisection and continues a row cut by the previous
// dispatch from the partial sum that dispatch left in `state`.
#extension GL_EXT_control_flow_attributes : require
#include "limits.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC4 = false;
// With VEC4, each invocation owns TC consecutive vec4s of columns: one entry load serves TC x loads (on
// lavapipe the cost is per load instruction).
layout(constant_id = 2) const uint TC = 1;

layout(std430, binding = 0) readonly buffer BufRows { uvec4 rows4[]; };
layout(std430, binding = 1) readonly buffer BufEnt { uvec2 ent2[]; };
layout(std430, binding = 2) readonly buffer BufB { vec4 b4[]; };
layout(std430, binding = 3) buffer BufX { vec4 x4[]; };
layout(std430, binding = 4) buffer BufS { vec4 state[]; };

layout(push_constant) uniform Params {
  uint nrows, k, off_rows4, off_ent2, off_b, off_x;  // offsets: rows in uvec4s, entries in uvec2s, b, x in floats
  uint t0, t1;       // the items of this dispatch
  uint groups;       // column groups: vec4s of columns with VEC4, else columns
} p;

vec4 acc[TC];  // a global: arrays sized by specialization constants are not passed to functions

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

void main() {
  const uint g0 = gl_GlobalInvocationID.x * TC;  // first column group of this invocation
  if (g0 >= p.groups) return;
  // The row of item t0: the first r with end_r + r >= t0 (finish items increase strictly with r).
  uint lo = 0u, hi = p.nrows - 1u;
  while (lo < hi) {
    const uint mid = (lo + hi) / 2u;
    if (rows4[p.off_rows4 + mid].x + mid >= p.t0) hi = mid; else lo = mid + 1u;
  }
  uint r = lo;
  uvec4 rec = rows4[p.off_rows4 + r];
  const uint first = (r == 0u ? 0u : rows4[p.off_rows4 + r - 1u].x) + r;  // the first item of row r
  const bool resume = p.t0 > first;
  [[unroll]] for (uint c = 0u; c < TC; ++c) acc[c] = resume && g0 + c < p.groups ? state[g0 + c] : vec4(0.0);
  for (uint t = p.t0; t < p.t1; ++t) {
    if (t < rec.x + r) {  // an entry of row r: entry index t − r
      const uvec2 e = ent2[p.off_ent2 + t - r];
      const float v = uintBitsToFloat(e.x);
      [[unroll]] for (uint c = 0u; c < TC; ++c)
        if (g0 + c < p.groups) acc[c] += v * load_x(e.y, g0 + c);
    } else {  // row r is complete
      const float inv_diag = uintBitsToFloat(rec.w);
      [[unroll]] for (uint c = 0u; c < TC; ++c)
        if (g0 + c < p.groups) store_x(rec.z, g0 + c, (load_b(rec.y, g0 + c) - acc[c]) * inv_diag);
      [[unroll]] for (uint c = 0u; c < TC; ++c) acc[c] = vec4(0.0);
      ++r;
      if (r < p.nrows) rec = rows4[p.off_rows4 + r];
    }
  }
  // A row cut by the end of this dispatch continues in the next.
  [[unroll]] for (uint c = 0u; c < TC; ++c)
    if (g0 + c < p.groups) state[g0 + c] = acc[c];
}
