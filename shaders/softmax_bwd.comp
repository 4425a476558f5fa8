#version 450
// Softmax backward, one invocation per row: dx = scale * y (dy - sum_c dy y) (ratbody::SoftmaxOp).
// Reference: kernels_ref/softmax.hpp. The host keeps cols <= 8192 (limits.glsl).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufY { vec4 y4[]; };
layout(std430, binding = 1) readonly buffer BufDy { vec4 dy4[]; };
layout(std430, binding = 2) buffer BufDx { vec4 dx4[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_y, off_dy, off_dx, row0;
  float scale;
} p;

float yv(uint i) { return y4[i >> 2][i & 3u]; }
float dyv(uint i) { return dy4[i >> 2][i & 3u]; }

void main() {
  const uint r = p.row0 + gl_GlobalInvocationID.x;
  if (r >= p.rows) return;
  const uint n = p.cols;
  float dot = 0.0;
  for (uint c = 0; c < n; ++c) dot += dyv(p.off_dy + r * n + c) * yv(p.off_y + r * n + c);
  for (uint c = 0; c < n; ++c) {
    const uint i = p.off_dx + r * n + c;
    dx4[i >> 2][i & 3u] = p.scale * yv(p.off_y + r * n + c) * (dyv(p.off_dy + r * n + c) - dot);
  }
}
