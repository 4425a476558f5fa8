#version 450
// Layer normalisation backward, one invocation per row (formulas: ratbody::LayerNormOp).
// Reference: kernels_ref/layernorm.hpp. Writes dx and xhat * dy; the host sums xhat * dy and dy over the
// rows (reduce_rows.comp) for dgamma and dbeta, in a fixed order. The host keeps cols <= 8192.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufX { vec4 x4[]; };
layout(std430, binding = 1) readonly buffer BufG { vec4 g4[]; };
layout(std430, binding = 2) readonly buffer BufMean { float mean[]; };
layout(std430, binding = 3) readonly buffer BufRstd { float rstd[]; };
layout(std430, binding = 4) readonly buffer BufDy { vec4 dy4[]; };
layout(std430, binding = 5) buffer BufDx { vec4 dx4[]; };
layout(std430, binding = 6) buffer BufXdy { vec4 xdy4[]; };  // rows x cols, packed, offset 0

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_g, off_mean, off_rstd, off_dy, off_dx, row0;
} p;

float ld(uint i, uint which) {
  if (which == 0u) return x4[i >> 2][i & 3u];
  if (which == 1u) return g4[i >> 2][i & 3u];
  return dy4[i >> 2][i & 3u];
}

void main() {
  const uint r = p.row0 + gl_GlobalInvocationID.x;
  if (r >= p.rows) return;
  const uint n = p.cols;
  const float mu = mean[p.off_mean + r], rs = rstd[p.off_rstd + r];
  float mg = 0.0, mgx = 0.0;
  for (uint c = 0; c < n; ++c) {
    const float xhat = (ld(p.off_x + r * n + c, 0u) - mu) * rs, g = ld(p.off_dy + r * n + c, 2u) * ld(p.off_g + c, 1u);
    mg += g;
    mgx += g * xhat;
  }
  mg /= float(n);
  mgx /= float(n);
  for (uint c = 0; c < n; ++c) {
    const float xhat = (ld(p.off_x + r * n + c, 0u) - mu) * rs, dy = ld(p.off_dy + r * n + c, 2u);
    const float g = dy * ld(p.off_g + c, 1u);
    const uint idx = p.off_dx + r * n + c, ix = r * n + c;
    dx4[idx >> 2][idx & 3u] = rs * (g - mg - xhat * mgx);
    xdy4[ix >> 2][ix & 3u] = xhat * dy;
  }
}
