#version 450
#extension GL_EXT_control_flow_attributes : require
// ARAP local step, one invocation per (vertex k, frame b): C_k = Σ_{f∋k} Σ_c w_fc (u_i − u_j)(v_i − v_j)ᵀ,
// R_k = polar3(C_k). Reference: kernels_ref/arap_local.cpp (same loops, same order). Vertex-major records
// (ratbody::ArapOp): U[(k·frames + b)·3 + d], R[(k·frames + b)·9 + 3r + c]; neighbouring invocations are the
// frames of one vertex, so they read the same mesh data.
#include "arap_polar3.glsl"
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufF { uint F[]; };
layout(std430, binding = 1) readonly buffer BufW { float w[]; };
layout(std430, binding = 2) readonly buffer BufE { float rest_edge[]; };
layout(std430, binding = 3) readonly buffer BufO { uint vf_offset[]; };
layout(std430, binding = 4) readonly buffer BufVF { uint vf_face[]; };
layout(std430, binding = 5) readonly buffer BufU { float U[]; };
layout(std430, binding = 6) writeonly buffer BufR { float R[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_F, off_w, off_e, off_o, off_vf, off_u, off_r;
  uint base;  // first (vertex, frame) record of this dispatch
} p;

vec3 pos(uint v, uint b) {
  const uint i = p.off_u + (v * p.frames + b) * 3u;
  return vec3(U[i], U[i + 1u], U[i + 2u]);
}

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x;
  if (g >= p.n * p.frames) return;
  const uint k = g / p.frames, b = g - k * p.frames;
  mat3 C = mat3(0.0);  // C[r][s]: row r, column s
  const uint a0 = vf_offset[p.off_o + k], a1 = vf_offset[p.off_o + k + 1u];
  for (uint a = a0; a < a1; ++a) {
    const uint f = vf_face[p.off_vf + a];
    const vec3 u[3] = vec3[3](pos(F[p.off_F + 3u * f], b), pos(F[p.off_F + 3u * f + 1u], b), pos(F[p.off_F + 3u * f + 2u], b));
    [[unroll]] for (int c = 0; c < 3; ++c) {
      const vec3 d = u[(c + 1) % 3] - u[(c + 2) % 3];
      const float wc = w[p.off_w + 3u * f + uint(c)];
      const uint e = p.off_e + 9u * f + 3u * uint(c);
      const vec3 ev = vec3(rest_edge[e], rest_edge[e + 1u], rest_edge[e + 2u]);
      [[unroll]] for (int r = 0; r < 3; ++r) [[unroll]] for (int s = 0; s < 3; ++s) C[r][s] += wc * d[r] * ev[s];
    }
  }
  const mat3 Rk = polar3(C);
  const uint o = p.off_r + g * 9u;
  [[unroll]] for (int r = 0; r < 3; ++r) [[unroll]] for (int s = 0; s < 3; ++s) R[o + uint(3 * r + s)] = Rk[r][s];
}
