#version 450
// The intersections of one Gaussian (in depth order p) per invocation (ratbody::SplatExpandOp; reference
// kernels_ref/splat_sort.hpp, splat_expand): its box's tiles row-major from offsets[p].
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufR { uvec4 rect[]; };
layout(std430, binding = 1) readonly buffer BufO { uint order[]; };
layout(std430, binding = 2) readonly buffer BufF { uint offsets[]; };
layout(std430, binding = 3) writeonly buffer BufT { uint tile[]; };
layout(std430, binding = 4) writeonly buffer BufG { uint gaussian[]; };

layout(push_constant) uniform Params {
  uint n, tiles_x, off_rect4, off_order, off_offsets, off_tile, off_gauss, base;
} p;

void main() {
  const uint q = p.base + gl_GlobalInvocationID.x;
  if (q >= p.n) return;
  const uint g = order[p.off_order + q];
  const uvec4 r = rect[p.off_rect4 + g];
  uint e = offsets[p.off_offsets + q];
  for (uint ty = r.y; ty < r.w; ++ty)
    for (uint tx = r.x; tx < r.z; ++tx) {
      tile[p.off_tile + e] = ty * p.tiles_x + tx;
      gaussian[p.off_gauss + e] = g;
      ++e;
    }
}
