#version 450
#extension GL_EXT_control_flow_attributes : require
// ARAP local step in the ring form, one invocation per (vertex k, FB frames):
//   C_k = Σ_{e ∈ ring(k)} (u_j − u_k) a_eᵀ,   R_k = polar3(C_k).
// Reference: kernels_ref/arap_local.cpp, arap_local_ring (same loop, same order); the ring table is
// kernels_ref/arap_topology.hpp's (one vec4 per entry: a_e, bits of j). Vertex-major records
// (ratbody::ArapOp): U[(k·frames + b)·3 + d], R[(k·frames + b)·6 + 3r + c], rows r = 0, 1 only.
// With FB = 4 an invocation takes four consecutive frames of one vertex: their 12 coordinates of a vertex are
// three vec4 loads, and one ring-entry load serves four frames (on lavapipe the cost is per load instruction).
#include "arap_polar3.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint FB = 1;  // frames per invocation: 1, or 4 (frames and off_u multiples of 4)

layout(std430, binding = 0) readonly buffer BufO { uint offset[]; };
layout(std430, binding = 1) readonly buffer BufT { vec4 table[]; };
layout(std430, binding = 2) readonly buffer BufU { vec4 U4[]; };
layout(std430, binding = 3) writeonly buffer BufR { vec4 R4[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_offset, off_table4, off_u, off_r;  // off_r in floats, a multiple of 4
  uint base;  // first invocation of this dispatch
} p;

vec3 P[4];  // a vertex's positions in this invocation's frames

void load_positions(uint v, uint b0) {
  const uint i = p.off_u + (v * p.frames + b0) * 3u;
  if (FB == 4u) {
    const vec4 q0 = U4[i / 4u], q1 = U4[i / 4u + 1u], q2 = U4[i / 4u + 2u];
    P[0] = q0.xyz;
    P[1] = vec3(q0.w, q1.xy);
    P[2] = vec3(q1.zw, q2.x);
    P[3] = q2.yzw;
  } else {
    P[0] = vec3(U4[i >> 2][i & 3u], U4[(i + 1u) >> 2][(i + 1u) & 3u], U4[(i + 2u) >> 2][(i + 2u) & 3u]);
  }
}

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x, groups = p.frames / FB;
  if (g >= p.n * groups) return;
  const uint k = g / groups, b0 = (g - k * groups) * FB;
  load_positions(k, b0);
  vec3 uk[4];
  mat3 C[4];  // used as C[f][r][s]: row r, column s (polar3's convention)
  [[unroll]] for (uint f = 0u; f < 4u; ++f) {
    uk[f] = P[f];
    C[f] = mat3(0.0);
  }
  const uint e0 = offset[p.off_offset + k], e1 = offset[p.off_offset + k + 1u];
  for (uint e = e0; e < e1; ++e) {
    const vec4 a = table[p.off_table4 + e];
    load_positions(floatBitsToUint(a.w), b0);
    [[unroll]] for (uint f = 0u; f < FB; ++f) {
      const vec3 d = P[f] - uk[f];
      [[unroll]] for (int r = 0; r < 3; ++r) [[unroll]] for (int s = 0; s < 3; ++s) C[f][r][s] += d[r] * a[s];
    }
  }
  mat3 Rk[4];
  [[unroll]] for (uint f = 0u; f < FB; ++f) Rk[f] = polar3(C[f]);
  if (FB == 4u) {  // four frames' 24 floats: six vec4 stores
    const uint o = (p.off_r + (k * p.frames + b0) * 6u) / 4u;
    R4[o] = vec4(Rk[0][0], Rk[0][1].x);
    R4[o + 1u] = vec4(Rk[0][1].yz, Rk[1][0].xy);
    R4[o + 2u] = vec4(Rk[1][0].z, Rk[1][1]);
    R4[o + 3u] = vec4(Rk[2][0], Rk[2][1].x);
    R4[o + 4u] = vec4(Rk[2][1].yz, Rk[3][0].xy);
    R4[o + 5u] = vec4(Rk[3][0].z, Rk[3][1]);
  } else {
    const uint o = p.off_r + (k * p.frames + b0) * 6u;
    [[unroll]] for (uint q = 0u; q < 6u; ++q) R4[(o + q) >> 2][(o + q) & 3u] = Rk[0][q / 3u][q % 3u];
  }
}
