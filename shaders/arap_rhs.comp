#version 450
#extension GL_EXT_control_flow_attributes : require
// Right-hand side of the ARAP global step, one invocation per (vertex k, frame b), a gather over k's faces:
//   rhs_k = Σ_{f∋k} Σ_{edges c of f through k} ± w_fc (R_f0 + R_f1 + R_f2)(v_i − v_j)
// (+ when k is the edge's first end). Reference: kernels_ref/arap_rhs.cpp (same loops, same order).
// Vertex-major records as in arap_local.comp.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufF { uint F[]; };
layout(std430, binding = 1) readonly buffer BufW { float w[]; };
layout(std430, binding = 2) readonly buffer BufE { float rest_edge[]; };
layout(std430, binding = 3) readonly buffer BufO { uint vf_offset[]; };
layout(std430, binding = 4) readonly buffer BufVF { uint vf_face[]; };
layout(std430, binding = 5) readonly buffer BufR { float R[]; };
layout(std430, binding = 6) writeonly buffer BufB { float rhs[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_F, off_w, off_e, off_o, off_vf, off_r, off_b;
  uint base;
} p;

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x;
  if (g >= p.n * p.frames) return;
  const uint k = g / p.frames, b = g - k * p.frames;
  vec3 acc = vec3(0.0);
  const uint a0 = vf_offset[p.off_o + k], a1 = vf_offset[p.off_o + k + 1u];
  for (uint a = a0; a < a1; ++a) {
    const uint f = vf_face[p.off_vf + a];
    const uint corner[3] = uint[3](F[p.off_F + 3u * f], F[p.off_F + 3u * f + 1u], F[p.off_F + 3u * f + 2u]);
    float Rsum[9];
    const uint r0 = p.off_r + (corner[0] * p.frames + b) * 9u, r1 = p.off_r + (corner[1] * p.frames + b) * 9u,
               r2 = p.off_r + (corner[2] * p.frames + b) * 9u;
    [[unroll]] for (uint q = 0u; q < 9u; ++q) Rsum[q] = R[r0 + q] + R[r1 + q] + R[r2 + q];
    [[unroll]] for (int c = 0; c < 3; ++c) {
      const uint i = corner[(c + 1) % 3], j = corner[(c + 2) % 3];
      if (i != k && j != k) continue;  // the edge opposite k's own corner (uniform: the lanes share k)
      const float wc = (i == k ? 1.0 : -1.0) * w[p.off_w + 3u * f + uint(c)];
      const uint e = p.off_e + 9u * f + 3u * uint(c);
      const vec3 ev = vec3(rest_edge[e], rest_edge[e + 1u], rest_edge[e + 2u]);
      [[unroll]] for (int r = 0; r < 3; ++r)
        acc[r] += wc * (Rsum[3 * r] * ev[0] + Rsum[3 * r + 1] * ev[1] + Rsum[3 * r + 2] * ev[2]);
    }
  }
  const uint o = p.off_b + g * 3u;
  rhs[o] = acc.x;
  rhs[o + 1u] = acc.y;
  rhs[o + 2u] = acc.z;
}
