#version 450
#extension GL_EXT_control_flow_attributes : require
// ARAP local step in the ring form, one invocation per (vertex k, FB frames):
//   C_k = Σ_{e ∈ ring(k)} (u_j − u_k) a_eᵀ,   R_k = polar3(C_k).
// Reference: kernels_ref/arap_local.cpp, arap_local_ring (same loop, same order); the ring table is
// kernels_ref/arap_topology.hpp's (one vec4 per entry: a_e, bits of j). Vertex-major records
// (ratbody::ArapOp): U[(k·frames + b)·3 + d], R[(k·frames + b)·6 + 3r + c], rows r = 0, 1 only.
// With FB a multiple of 4 an invocation takes FB consecutive frames of one vertex: each four frames'
// 12 coordinates of a vertex are three vec4 loads, and one ring-entry load (and one loop iteration, whose
// fixed cost on lavapipe is large) serves FB frames.
#include "arap_polar3.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint FB = 1;  // frames per invocation: 1, 4 or 8 (frames, off_u multiples of FB, 4)

layout(std430, binding = 0) readonly buffer BufO { uint offset[]; };
layout(std430, binding = 1) readonly buffer BufT { vec4 table[]; };
layout(std430, binding = 2) readonly buffer BufU { vec4 U4[]; };
layout(std430, binding = 3) writeonly buffer BufR { vec4 R4[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_offset, off_table4, off_u, off_r;  // off_r in floats, a multiple of 4
  uint base;  // first invocation of this dispatch
} p;

// Globals: arrays sized by specialization constants are not passed to functions.
vec3 P[FB];   // a vertex's positions in this invocation's frames
vec3 uk[FB];  // vertex k's own
mat3 C[FB];   // used as C[f][r][s]: row r, column s (polar3's convention)

void load_positions(uint v, uint b0) {
  const uint i = p.off_u + (v * p.frames + b0) * 3u;
  if (FB % 4u == 0u) {
    [[unroll]] for (uint q = 0u; q < FB / 4u; ++q) {
      const uint o = i / 4u + 3u * q;
      const vec4 q0 = U4[o], q1 = U4[o + 1u], q2 = U4[o + 2u];
      P[4u * q] = q0.xyz;
      P[4u * q + 1u] = vec3(q0.w, q1.xy);
      P[4u * q + 2u] = vec3(q1.zw, q2.x);
      P[4u * q + 3u] = q2.yzw;
    }
  } else {
    P[0] = vec3(U4[i >> 2][i & 3u], U4[(i + 1u) >> 2][(i + 1u) & 3u], U4[(i + 2u) >> 2][(i + 2u) & 3u]);
  }
}

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x, groups = p.frames / FB;
  if (g >= p.n * groups) return;
  const uint k = g / groups, b0 = (g - k * groups) * FB;
  load_positions(k, b0);
  [[unroll]] for (uint f = 0u; f < FB; ++f) {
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
  if (FB % 4u == 0u) {  // each four frames' 24 floats: six vec4 stores
    [[unroll]] for (uint q = 0u; q < FB / 4u; ++q) {
      mat3 Rk[4];
      [[unroll]] for (uint f = 0u; f < 4u; ++f) Rk[f] = polar3(C[4u * q + f]);
      const uint o = (p.off_r + (k * p.frames + b0 + 4u * q) * 6u) / 4u;
      R4[o] = vec4(Rk[0][0], Rk[0][1].x);
      R4[o + 1u] = vec4(Rk[0][1].yz, Rk[1][0].xy);
      R4[o + 2u] = vec4(Rk[1][0].z, Rk[1][1]);
      R4[o + 3u] = vec4(Rk[2][0], Rk[2][1].x);
      R4[o + 4u] = vec4(Rk[2][1].yz, Rk[3][0].xy);
      R4[o + 5u] = vec4(Rk[3][0].z, Rk[3][1]);
    }
  } else {
    const mat3 Rk = polar3(C[0]);
    const uint o = p.off_r + (k * p.frames + b0) * 6u;
    [[unroll]] for (uint q = 0u; q < 6u; ++q) R4[(o + q) >> 2][(o + q) & 3u] = Rk[q / 3u][q % 3u];
  }
}
