#version 450
// Per sorted intersection s (ratbody::SplatTileRangesOp; reference kernels_ref/splat_sort.hpp): the tile's start
// and end where the tile changes, its Gaussian, and slot_of[value] = s. ranges is zeroed by the host first.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufT { uint sorted_tile[]; };
layout(std430, binding = 1) readonly buffer BufV { uint sorted_value[]; };
layout(std430, binding = 2) readonly buffer BufG { uint gaussian[]; };
layout(std430, binding = 3) writeonly buffer BufR { uint ranges[]; };
layout(std430, binding = 4) writeonly buffer BufS { uint sorted_gaussian[]; };
layout(std430, binding = 5) writeonly buffer BufO { uint slot_of[]; };

layout(push_constant) uniform Params {
  uint m, off_tile, off_value, off_gauss, off_ranges, off_sg, off_slot, base;
} p;

void main() {
  const uint s = p.base + gl_GlobalInvocationID.x;
  if (s >= p.m) return;
  const uint t = sorted_tile[p.off_tile + s];
  if (s == 0u || sorted_tile[p.off_tile + s - 1u] != t) ranges[p.off_ranges + 2u * t] = s;
  if (s + 1u == p.m || sorted_tile[p.off_tile + s + 1u] != t) ranges[p.off_ranges + 2u * t + 1u] = s + 1u;
  const uint v = sorted_value[p.off_value + s];
  sorted_gaussian[p.off_sg + s] = gaussian[p.off_gauss + v];
  slot_of[p.off_slot + v] = s;
}
