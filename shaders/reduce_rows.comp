#version 450
// Sum over rows: y[c] = sum_r x[r, c] for a row-major rows x cols matrix. Reference: kernels_ref/reduce.cpp.
// Pass 1 splits the rows into chunks of `chunk` rows (gl_WorkGroupID.y picks the chunk) and writes one
// partial sum per chunk and column; pass 2 (the same kernel on the partials) sums the chunks. Each sum runs
// in row order in one invocation, and the chunking depends only on the shape: reproducible bit for bit.
// The chunk is at most 65535 rows (the host keeps it so; see limits.glsl).
// With VEC4 (cols and offsets multiples of 4) an invocation sums four adjacent columns with vec4 loads.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC4 = false;

layout(std430, binding = 0) readonly buffer BufX { vec4 x4[]; };
layout(std430, binding = 1) buffer BufY { vec4 y4[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_y, chunk;
} p;

void main() {
  const uint r0 = gl_WorkGroupID.y * p.chunk;
  const uint r1 = min(r0 + p.chunk, p.rows);
  if (VEC4) {
    const uint c4 = gl_GlobalInvocationID.x, cols4 = p.cols / 4;
    if (c4 >= cols4) return;
    vec4 s = vec4(0.0);
    for (uint r = r0; r < r1; ++r) s += x4[p.off_x / 4 + r * cols4 + c4];
    y4[p.off_y / 4 + gl_WorkGroupID.y * cols4 + c4] = s;
  } else {
    const uint c = gl_GlobalInvocationID.x;
    if (c >= p.cols) return;
    float s = 0.0;
    for (uint r = r0; r < r1; ++r) {
      const uint i = p.off_x + r * p.cols + c;
      s += x4[i >> 2][i & 3u];
    }
    const uint o = p.off_y + gl_WorkGroupID.y * p.cols + c;
    y4[o >> 2][o & 3u] = s;
  }
}
