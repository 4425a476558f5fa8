#version 450
// Row-wise softmax of scale * x with an optional keep mask, one invocation per row
// (formulas: ratbody::SoftmaxOp). Reference: kernels_ref/softmax.hpp. The row maximum is subtracted before
// exp; masked entries and rows with nothing kept are 0. The host keeps cols <= 8192 (limits.glsl).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufX { vec4 x4[]; };
layout(std430, binding = 1) readonly buffer BufKeep { vec4 k4[]; };
layout(std430, binding = 2) buffer BufY { vec4 y4[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_keep, off_y, rows_per_mask, row0;  // rows_per_mask 0: no mask
  float scale;
} p;

float xv(uint r, uint c) {
  const uint i = p.off_x + r * p.cols + c;
  return p.scale * x4[i >> 2][i & 3u];
}
bool kept(uint r, uint c) {
  if (p.rows_per_mask == 0u) return true;
  const uint i = p.off_keep + (r / p.rows_per_mask) * p.cols + c;
  return k4[i >> 2][i & 3u] != 0.0;
}

void main() {
  const uint r = p.row0 + gl_GlobalInvocationID.x;
  if (r >= p.rows) return;
  float mx = -3.402823466e38;
  bool any = false;
  for (uint c = 0; c < p.cols; ++c)
    if (kept(r, c)) {
      mx = max(mx, xv(r, c));
      any = true;
    }
  float sum = 0.0;
  for (uint c = 0; c < p.cols; ++c)
    if (kept(r, c)) sum += exp(xv(r, c) - mx);
  const float inv = any ? 1.0 / sum : 0.0;
  for (uint c = 0; c < p.cols; ++c) {
    const uint i = p.off_y + r * p.cols + c;
    y4[i >> 2][i & 3u] = kept(r, c) ? exp(xv(r, c) - mx) * inv : 0.0;
  }
}
