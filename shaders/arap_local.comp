#version 450
#extension GL_EXT_control_flow_attributes : require
// ARAP local step in the ring form, one invocation per (vertex k, frame b):
//   C_k = Σ_{e ∈ ring(k)} (u_j − u_k) a_eᵀ,   R_k = polar3(C_k).
// Reference: kernels_ref/arap_local.cpp, arap_local_ring (same loop, same order); the ring table is
// kernels_ref/arap_topology.hpp's (one vec4 per entry: a_e, bits of j). Vertex-major records
// (ratbody::ArapOp): U[(k·frames + b)·3 + d], R[(k·frames + b)·12 + 4r + c] (rows padded to vec4s); neighbouring invocations are the
// frames of one vertex, so they read the same ring entries.
#include "arap_polar3.glsl"
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufO { uint offset[]; };
layout(std430, binding = 1) readonly buffer BufT { vec4 table[]; };
layout(std430, binding = 2) readonly buffer BufU { float U[]; };
layout(std430, binding = 3) writeonly buffer BufR { vec4 R4[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_offset, off_table4, off_u, off_r;  // off_r in floats, a multiple of 4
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
  const vec3 uk = pos(k, b);
  mat3 C = mat3(0.0);  // used as C[r][s]: row r, column s (polar3's convention)
  const uint e0 = offset[p.off_offset + k], e1 = offset[p.off_offset + k + 1u];
  for (uint e = e0; e < e1; ++e) {
    const vec4 a = table[p.off_table4 + e];
    const vec3 d = pos(floatBitsToUint(a.w), b) - uk;
    [[unroll]] for (int r = 0; r < 3; ++r) [[unroll]] for (int s = 0; s < 3; ++s) C[r][s] += d[r] * a[s];
  }
  const mat3 Rk = polar3(C);
  const uint o = p.off_r / 4u + g * 3u;  // rows padded to vec4s: three stores
  [[unroll]] for (int r = 0; r < 3; ++r) R4[o + uint(r)] = vec4(Rk[r][0], Rk[r][1], Rk[r][2], 0.0);
}
