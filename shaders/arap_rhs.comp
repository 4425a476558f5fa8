#version 450
// Right-hand side of the ARAP global step in the ring form, one invocation per (vertex k, frame b):
//   b_k = Σ_{e ∈ ring(k)} R_j g_e.
// Reference: kernels_ref/arap_rhs.cpp, arap_rhs_ring (same loop, same order); ring table as in
// arap_local.comp (one vec4 per entry: g_e, bits of j). Vertex-major records as in arap_local.comp.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufO { uint offset[]; };
layout(std430, binding = 1) readonly buffer BufT { vec4 table[]; };
layout(std430, binding = 2) readonly buffer BufR { vec4 R4[]; };
layout(std430, binding = 3) writeonly buffer BufB { float rhs[]; };

layout(push_constant) uniform Params {
  uint n, frames, off_offset, off_table4, off_r, off_b;
  uint base;
} p;

void main() {
  const uint g = p.base + gl_GlobalInvocationID.x;
  if (g >= p.n * p.frames) return;
  const uint k = g / p.frames, b = g - k * p.frames;
  vec3 acc = vec3(0.0);
  const uint e0 = offset[p.off_offset + k], e1 = offset[p.off_offset + k + 1u];
  for (uint e = e0; e < e1; ++e) {
    const vec4 t = table[p.off_table4 + e];
    const uint r = p.off_r / 4u + (floatBitsToUint(t.w) * p.frames + b) * 3u;  // three padded rows
    const vec4 r0 = R4[r], r1 = R4[r + 1u], r2 = R4[r + 2u];
    acc.x += r0.x * t.x + r0.y * t.y + r0.z * t.z;
    acc.y += r1.x * t.x + r1.y * t.y + r1.z * t.z;
    acc.z += r2.x * t.x + r2.y * t.y + r2.z * t.z;
  }
  const uint o = p.off_b + g * 3u;
  rhs[o] = acc.x;
  rhs[o + 1u] = acc.y;
  rhs[o + 2u] = acc.z;
}
