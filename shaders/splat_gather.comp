#version 450
// The 2D gradient of one Gaussian per invocation (ratbody::SplatGatherOp; reference kernels_ref/splat_sort.hpp,
// splat_gather): the sum of its intersections' slots in expanded order (its tiles row-major). No atomics.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufO { uint order[]; };
layout(std430, binding = 1) readonly buffer BufF { uint offsets[]; };
layout(std430, binding = 2) readonly buffer BufS { uint slot_of[]; };
layout(std430, binding = 3) readonly buffer BufL { vec4 slots[]; };
layout(std430, binding = 4) writeonly buffer BufG { vec4 grad[]; };

layout(push_constant) uniform Params {
  uint n, off_order, off_offsets, off_slot, off_slots4, off_grad4, base;
} p;

void main() {
  const uint q = p.base + gl_GlobalInvocationID.x;
  if (q >= p.n) return;
  vec4 a = vec4(0.0), b = vec4(0.0), c = vec4(0.0);
  const uint e1 = offsets[p.off_offsets + q + 1u];
  for (uint e = offsets[p.off_offsets + q]; e < e1; ++e) {
    const uint s = p.off_slots4 + 3u * slot_of[p.off_slot + e];
    a += slots[s];
    b += slots[s + 1u];
    c += slots[s + 2u];
  }
  const uint o = p.off_grad4 + 3u * order[p.off_order + q];
  grad[o] = a;
  grad[o + 1u] = b;
  grad[o + 2u] = c;
}
