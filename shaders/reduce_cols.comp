#version 450
// Sum over columns: y[r] = sum_c x[r, c] for a row-major rows x cols matrix. Reference: kernels_ref/reduce.cpp.
// One workgroup per row: invocation i sums columns i, i+LX, ... in order, then invocation 0 adds the LX
// partial sums in order. The order depends only on LX: reproducible bit for bit.
layout(local_size_x_id = 0) in;
layout(constant_id = 0) const uint LX = 64;  // the same constant as the local size

layout(std430, binding = 0) readonly buffer BufX { float x[]; };
layout(std430, binding = 1) buffer BufY { float y[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_y, row0;
} p;

shared float partial[LX];

void main() {
  const uint r = p.row0 + gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x;
  const uint t = gl_LocalInvocationID.x;
  float s = 0.0;
  if (r < p.rows)
    for (uint c = t; c < p.cols; c += LX) s += x[p.off_x + r * p.cols + c];
  partial[t] = s;
  barrier();
  if (t == 0u && r < p.rows) {
    float total = 0.0;
    for (uint i = 0; i < LX; ++i) total += partial[i];
    y[p.off_y + r] = total;
  }
}
