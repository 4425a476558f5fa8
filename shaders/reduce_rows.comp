#version 450
// Sum over rows: y[c] = sum_r x[r, c] for a row-major rows x cols matrix. Reference: kernels_ref/reduce.cpp.
// Pass 1 splits the rows into chunks of `chunk` rows (gl_WorkGroupID.y picks the chunk) and writes one
// partial sum per chunk and column; pass 2 (the same kernel on the partials) sums the chunks. Each sum runs
// in row order in one invocation, and the chunking depends only on the shape: reproducible bit for bit.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufX { float x[]; };
layout(std430, binding = 1) buffer BufY { float y[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_y, chunk;
} p;

void main() {
  const uint c = gl_GlobalInvocationID.x;
  if (c >= p.cols) return;
  const uint r0 = gl_WorkGroupID.y * p.chunk;
  const uint r1 = min(r0 + p.chunk, p.rows);
  float s = 0.0;
  for (uint r = r0; r < r1; ++r) s += x[p.off_x + r * p.cols + c];
  y[p.off_y + gl_WorkGroupID.y * p.cols + c] = s;
}
