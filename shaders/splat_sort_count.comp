#version 450
// One pass of the stable LSD radix sort (ratbody::SplatSortOp; reference kernels_ref/splat_sort.hpp): the counts
// of the 16 values of the digit (key >> shift) & 15 in each block of 256 keys, digit-major: hist[d · blocks + b].
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufK { uint keys[]; };
layout(std430, binding = 1) writeonly buffer BufH { uint hist[]; };

layout(push_constant) uniform Params {
  uint n, blocks, shift, off_k, base;
} p;

void main() {
  const uint b = p.base + gl_GlobalInvocationID.x;
  if (b >= p.blocks) return;
  uint c[16];
  for (uint d = 0u; d < 16u; ++d) c[d] = 0u;
  const uint j1 = min(p.n, (b + 1u) * 256u);
  for (uint j = b * 256u; j < j1; ++j) c[(keys[p.off_k + j] >> p.shift) & 15u] += 1u;
  for (uint d = 0u; d < 16u; ++d) hist[d * p.blocks + b] = c[d];
}
