#version 450
// Layer normalisation forward, one invocation per row (formulas: ratbody::LayerNormOp).
// Reference: kernels_ref/layernorm.hpp. Saves mean and rstd per row for layernorm_bwd.comp.
// VEC4 when cols and every offset are multiples of 4. The host keeps cols <= 8192 (three passes per
// row: limits.glsl).
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC4 = false;

layout(std430, binding = 0) readonly buffer BufX { vec4 x4[]; };
layout(std430, binding = 1) readonly buffer BufG { vec4 g4[]; };
layout(std430, binding = 2) readonly buffer BufB { vec4 b4[]; };
layout(std430, binding = 3) buffer BufY { vec4 y4[]; };
layout(std430, binding = 4) buffer BufMean { float mean[]; };
layout(std430, binding = 5) buffer BufRstd { float rstd[]; };

layout(push_constant) uniform Params {
  uint rows, cols, off_x, off_g, off_b, off_y, off_mean, off_rstd, row0;
  float eps;
} p;

float at(uint i) { return x4[i >> 2][i & 3u]; }

void main() {
  const uint r = p.row0 + gl_GlobalInvocationID.x;
  if (r >= p.rows) return;
  const uint n = p.cols, base = p.off_x + r * n, ybase = p.off_y + r * n;
  float mu = 0.0, var = 0.0;
  if (VEC4) {
    vec4 s = vec4(0.0);
    for (uint q = 0; q < n / 4; ++q) s += x4[base / 4 + q];
    mu = (((s.x + s.y) + s.z) + s.w) / float(n);
    vec4 s2 = vec4(0.0);
    for (uint q = 0; q < n / 4; ++q) {
      const vec4 d = x4[base / 4 + q] - mu;
      s2 += d * d;
    }
    var = (((s2.x + s2.y) + s2.z) + s2.w) / float(n);
    const float rs = inversesqrt(var + p.eps);
    for (uint q = 0; q < n / 4; ++q)
      y4[ybase / 4 + q] = (x4[base / 4 + q] - mu) * rs * g4[p.off_g / 4 + q] + b4[p.off_b / 4 + q];
    mean[p.off_mean + r] = mu;
    rstd[p.off_rstd + r] = rs;
  } else {
    for (uint c = 0; c < n; ++c) mu += at(base + c);
    mu /= float(n);
    for (uint c = 0; c < n; ++c) {
      const float d = at(base + c) - mu;
      var += d * d;
    }
    var /= float(n);
    const float rs = inversesqrt(var + p.eps);
    for (uint c = 0; c < n; ++c) {
      const uint ig = p.off_g + c, ib = p.off_b + c, iy = ybase + c;
      y4[iy >> 2][iy & 3u] = (at(base + c) - mu) * rs * g4[ig >> 2][ig & 3u] + b4[ib >> 2][ib & 3u];
    }
    mean[p.off_mean + r] = mu;
    rstd[p.off_rstd + r] = rs;
  }
}
