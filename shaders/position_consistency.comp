#version 450
// L_p per point and the four contributions of its gradient (ratbody::PositionConsistencyOp), one invocation
// per (frame, point). Reference: kernels_ref/position_consistency.hpp, position_consistency_terms (same
// formulas, same order); shaders/position_consistency_gather.comp sums the contributions per point.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufN { uint nb[]; };     // 3 per point: a, b, c
layout(std430, binding = 1) readonly buffer BufC { vec4 coef[]; };   // w_a, w_b, w_c, η
layout(std430, binding = 2) readonly buffer BufX { float x[]; };     // frames × n × 3
layout(std430, binding = 3) writeonly buffer BufD { float dist[]; }; // frames × n
layout(std430, binding = 4) writeonly buffer BufT { vec4 terms[]; }; // frames × n × 4

layout(push_constant) uniform Params {
  uint frames, n, off_nb, off_coef4, off_x, off_d, row0;
  float scale;
} p;

vec3 point(uint frame, uint i) {
  const uint o = p.off_x + (frame * p.n + i) * 3u;
  return vec3(x[o], x[o + 1u], x[o + 2u]);
}

void main() {
  const uint g_id = p.row0 + gl_GlobalInvocationID.x;
  if (g_id >= p.frames * p.n) return;
  const uint b = g_id / p.n, j = g_id - b * p.n;
  const uint o = p.off_nb + 3u * j;
  const vec3 xj = point(b, j), xa = point(b, nb[o]), xb = point(b, nb[o + 1u]), xc = point(b, nb[o + 2u]);
  const vec4 w = coef[p.off_coef4 + j];
  const vec3 e1 = xb - xa, e2 = xc - xa, nv = cross(e1, e2);
  const float len = sqrt(dot(nv, nv)), root = sqrt(len);
  const vec3 m = len > 0.0 ? nv / root : vec3(0.0);
  const vec3 r = xj - w.x * xa - w.y * xb - w.z * xc - w.w * m;
  const float rn = sqrt(dot(r, r));
  dist[p.off_d + g_id] = rn;
  vec3 g = vec3(0.0), g1 = vec3(0.0), g2 = vec3(0.0);
  if (rn > 0.0) {
    g = p.scale * r / rn;
    if (len > 0.0) {
      const vec3 gm = -w.w * g;
      const float nd = dot(nv, gm) / (len * len);
      const vec3 gn = (gm - 0.5 * nv * nd) / root;
      g1 = cross(e2, gn);
      g2 = cross(gn, e1);
    }
  }
  const uint t = 4u * g_id;
  terms[t] = vec4(g, 0.0);
  terms[t + 1u] = vec4(-w.x * g - g1 - g2, 0.0);
  terms[t + 2u] = vec4(-w.y * g + g1, 0.0);
  terms[t + 3u] = vec4(-w.z * g + g2, 0.0);
}
