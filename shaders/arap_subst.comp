#version 450
// Sparse substitution with many right-hand sides (the triangular solves of the ARAP global step).
// Reference: kernels_ref/arap_subst.cpp. Row r of `rows` (uvec4: entry end, in row, out row, inv_diag bits)
// computes x[out][c] = (b[in][c] − Σ_e val_e x[col_e][c]) · inv_diag for this invocation's columns c (one
// vec4 of columns with VEC4, else one column). Each invocation walks the rows in order (a sequential
// solve per column group: the parallelism is the number of right-hand sides).
//
// The walk is split into dispatches by "items" (limits.glsl counts every loop iteration): row r owns the
// items [end_{r−1} + r, end_r + r], one per entry and one that finishes it. A dispatch walks, whole, the rows
// whose first item lies in [t0, t1), found by bisection; a row is never cut, so the host keeps t1 − t0 at
// most kMaxLoopIterations, which leaves room for the last row's entries and the bisection.
// Rows are walked by two nested loops with uniform bounds, so the finishing loads and stores run once per row
// (a single loop over items with a branch per item cost lavapipe both sides' memory operations every item).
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
  // The first row r whose first item end_{r−1} + r is at least t0 (first items increase strictly with r).
  uint lo = 0u, hi = p.nrows;
  while (lo < hi) {
    const uint mid = (lo + hi) / 2u;
    if ((mid == 0u ? 0u : rows4[p.off_rows4 + mid - 1u].x) + mid >= p.t0) hi = mid; else lo = mid + 1u;
  }
  uint e = lo == 0u ? 0u : rows4[p.off_rows4 + lo - 1u].x;  // the first entry of row lo
  for (uint r = lo; r < p.nrows && e + r < p.t1; ++r) {
    const uvec4 rec = rows4[p.off_rows4 + r];
    [[unroll]] for (uint c = 0u; c < TC; ++c) acc[c] = vec4(0.0);
    for (; e < rec.x; ++e) {
      const uvec2 en = ent2[p.off_ent2 + e];
      const float v = uintBitsToFloat(en.x);
      [[unroll]] for (uint c = 0u; c < TC; ++c)
        if (g0 + c < p.groups) acc[c] += v * load_x(en.y, g0 + c);
    }
    const float inv_diag = uintBitsToFloat(rec.w);
    [[unroll]] for (uint c = 0u; c < TC; ++c)
      if (g0 + c < p.groups) store_x(rec.z, g0 + c, (load_b(rec.y, g0 + c) - acc[c]) * inv_diag);
  }
}
