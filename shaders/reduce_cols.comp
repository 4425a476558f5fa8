#version 450
// Sum over columns: y[r * nchunks + q] = sum of x[r, c] over the q-th chunk of `chunk` columns, for a
// row-major rows x cols matrix. Reference: kernels_ref/reduce.cpp. With one chunk this is the row sum;
// longer rows take two passes (this kernel again on the rows x nchunks partials), since an invocation
// may loop at most kMaxLoopIterations times (limits.glsl). One invocation per (row, chunk), columns in
// order (with VEC4: four running sums over c = 4q + lane, added in lane order at the end). The order
// depends only on the shape: reproducible bit for bit.
#extension GL_GOOGLE_include_directive : require
#include "limits.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC4 = false;

layout(std430, binding = 0) readonly buffer BufX { vec4 x4[]; };
layout(std430, binding = 1) buffer BufY { float y[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_y, row0, chunk;  // chunk: columns per invocation (a multiple of 4 with VEC4)
} p;

void main() {
  const uint r = p.row0 + gl_GlobalInvocationID.x;
  if (r >= p.rows) return;
  const uint q = gl_WorkGroupID.y, nchunks = gl_NumWorkGroups.y;
  const uint c0 = q * p.chunk, c1 = min(c0 + p.chunk, p.cols);
  float total;
  if (VEC4) {
    const uint base = (p.off_x + r * p.cols) / 4;
    vec4 s = vec4(0.0);
    for (uint c4 = c0 / 4; c4 < c1 / 4; ++c4) s += x4[base + c4];
    total = ((s.x + s.y) + s.z) + s.w;
  } else {
    total = 0.0;
    for (uint c = c0; c < c1; ++c) {
      const uint i = p.off_x + r * p.cols + c;
      total += x4[i >> 2][i & 3u];
    }
  }
  y[p.off_y + r * nchunks + q] = total;
}
