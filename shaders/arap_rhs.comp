#version 450
#extension GL_EXT_control_flow_attributes : require
// Right-hand side of the ARAP global step in the ring form, one invocation per (vertex k, FB frames):
//   b_k = Σ_{e ∈ ring(k)} R_j g_e,   R_j's rows 0 and 1 read (6 floats), row 2 their cross product.
// Reference: kernels_ref/arap_rhs.cpp, arap_rhs_ring (same loop, same order); ring table as in
// arap_local.comp (one vec4 per entry: g_e, bits of j). Vertex-major records as in arap_local.comp; with
// FB a multiple of 4, one ring-entry load (and one loop iteration, whose fixed cost on lavapipe is large)
// serves FB frames, each four frames' 24 rotation floats are six vec4 loads and their 12 outputs three
// vec4 stores.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint FB = 1;  // frames per invocation: 1, 4 or 8 (frames, off_b multiples of FB, 4)

layout(std430, binding = 0) readonly buffer BufO { uint offset[]; };
layout(std430, binding = 1) readonly buffer BufT { vec4 table[]; };
layout(std430, binding = 2) readonly buffer BufR { vec4 R4[]; };
layout(std430, binding = 3) writeonly buffer BufB { vec4 rhs4[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_offset, off_table4, off_r, off_b;
  uint base;
} p;

float R1(uint i) { return R4[i >> 2][i & 3u]; }

vec3 acc[FB];  // a global: arrays sized by specialization constants are not passed to functions

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x, groups = p.frames / FB;
  if (g >= p.n * groups) return;
  const uint k = g / groups, b0 = (g - k * groups) * FB;
  [[unroll]] for (uint f = 0u; f < FB; ++f) acc[f] = vec3(0.0);
  const uint e0 = offset[p.off_offset + k], e1 = offset[p.off_offset + k + 1u];
  for (uint e = e0; e < e1; ++e) {
    const vec4 t = table[p.off_table4 + e];
    const uint r = p.off_r + (floatBitsToUint(t.w) * p.frames + b0) * 6u;
    vec3 row0[FB], row1[FB];
    if (FB % 4u == 0u) {
      [[unroll]] for (uint q = 0u; q < FB / 4u; ++q) {
        const uint o = r / 4u + 6u * q, f = 4u * q;
        const vec4 q0 = R4[o], q1 = R4[o + 1u], q2 = R4[o + 2u], q3 = R4[o + 3u], q4 = R4[o + 4u], q5 = R4[o + 5u];
        row0[f] = q0.xyz;                    row1[f] = vec3(q0.w, q1.xy);
        row0[f + 1u] = vec3(q1.zw, q2.x);    row1[f + 1u] = q2.yzw;
        row0[f + 2u] = q3.xyz;               row1[f + 2u] = vec3(q3.w, q4.xy);
        row0[f + 3u] = vec3(q4.zw, q5.x);    row1[f + 3u] = q5.yzw;
      }
    } else {
      row0[0] = vec3(R1(r), R1(r + 1u), R1(r + 2u));
      row1[0] = vec3(R1(r + 3u), R1(r + 4u), R1(r + 5u));
    }
    [[unroll]] for (uint f = 0u; f < FB; ++f) {
      const vec3 a = row0[f], b = row1[f];
      const vec3 c = vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
      acc[f].x += a.x * t.x + a.y * t.y + a.z * t.z;
      acc[f].y += b.x * t.x + b.y * t.y + b.z * t.z;
      acc[f].z += c.x * t.x + c.y * t.y + c.z * t.z;
    }
  }
  const uint o = p.off_b + (k * p.frames + b0) * 3u;
  if (FB % 4u == 0u) {
    [[unroll]] for (uint q = 0u; q < FB / 4u; ++q) {
      const uint w = o / 4u + 3u * q, f = 4u * q;
      rhs4[w] = vec4(acc[f], acc[f + 1u].x);
      rhs4[w + 1u] = vec4(acc[f + 1u].yz, acc[f + 2u].xy);
      rhs4[w + 2u] = vec4(acc[f + 2u].z, acc[f + 3u]);
    }
  } else {
    [[unroll]] for (uint d = 0u; d < 3u; ++d) rhs4[(o + d) >> 2][(o + d) & 3u] = acc[0][d];
  }
}
