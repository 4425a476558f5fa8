#version 450
#extension GL_EXT_control_flow_attributes : require
// Right-hand side of the ARAP global step in the ring form, one invocation per (vertex k, FB frames):
//   b_k = Σ_{e ∈ ring(k)} R_j g_e.
// Reference: kernels_ref/arap_rhs.cpp, arap_rhs_ring (same loop, same order); ring table as in
// arap_local.comp (one vec4 per entry: g_e, bits of j). Vertex-major records as in arap_local.comp; with
// FB = 4 one ring-entry load serves four frames and the 12 outputs are three vec4 stores.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint FB = 1;  // frames per invocation: 1, or 4 (frames and off_b multiples of 4)

layout(std430, binding = 0) readonly buffer BufO { uint offset[]; };
layout(std430, binding = 1) readonly buffer BufT { vec4 table[]; };
layout(std430, binding = 2) readonly buffer BufR { vec4 R4[]; };
layout(std430, binding = 3) writeonly buffer BufB { vec4 rhs4[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_offset, off_table4, off_r, off_b;
  uint base;
} p;

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x, groups = p.frames / FB;
  if (g >= p.n * groups) return;
  const uint k = g / groups, b0 = (g - k * groups) * FB;
  vec3 acc[4] = vec3[4](vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0));
  const uint e0 = offset[p.off_offset + k], e1 = offset[p.off_offset + k + 1u];
  for (uint e = e0; e < e1; ++e) {
    const vec4 t = table[p.off_table4 + e];
    const uint r = p.off_r / 4u + (floatBitsToUint(t.w) * p.frames + b0) * 3u;  // three padded rows per frame
    [[unroll]] for (uint f = 0u; f < FB; ++f) {
      const vec4 r0 = R4[r + 3u * f], r1 = R4[r + 3u * f + 1u], r2 = R4[r + 3u * f + 2u];
      acc[f].x += r0.x * t.x + r0.y * t.y + r0.z * t.z;
      acc[f].y += r1.x * t.x + r1.y * t.y + r1.z * t.z;
      acc[f].z += r2.x * t.x + r2.y * t.y + r2.z * t.z;
    }
  }
  const uint o = p.off_b + (k * p.frames + b0) * 3u;
  if (FB == 4u) {
    rhs4[o / 4u] = vec4(acc[0], acc[1].x);
    rhs4[o / 4u + 1u] = vec4(acc[1].yz, acc[2].xy);
    rhs4[o / 4u + 2u] = vec4(acc[2].z, acc[3]);
  } else {
    [[unroll]] for (uint d = 0u; d < 3u; ++d) rhs4[(o + d) >> 2][(o + d) & 3u] = acc[0][d];
  }
}
