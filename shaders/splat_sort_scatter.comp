#version 450
// One pass of the stable LSD radix sort: each block of 256 (key, value) pairs, in order, to the ranks the scanned
// digit counts give it (rank = scan[d · blocks + b] + the block's earlier pairs with digit d). No atomics.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufK { uint keys_in[]; };
layout(std430, binding = 1) readonly buffer BufV { uint values_in[]; };
layout(std430, binding = 2) readonly buffer BufS { uint scan[]; };
layout(std430, binding = 3) writeonly buffer BufKO { uint keys_out[]; };
layout(std430, binding = 4) writeonly buffer BufVO { uint values_out[]; };

layout(push_constant) uniform Params {
  uint n, blocks, shift, off_kin, off_vin, off_kout, off_vout, iota, base;
} p;

void main() {
  const uint b = p.base + gl_GlobalInvocationID.x;
  if (b >= p.blocks) return;
  uint c[16];
  for (uint d = 0u; d < 16u; ++d) c[d] = scan[d * p.blocks + b];
  const uint j1 = min(p.n, (b + 1u) * 256u);
  for (uint j = b * 256u; j < j1; ++j) {
    const uint k = keys_in[p.off_kin + j];
    const uint d = (k >> p.shift) & 15u;
    const uint dst = c[d];
    c[d] = dst + 1u;
    keys_out[p.off_kout + dst] = k;
    values_out[p.off_vout + dst] = p.iota != 0u ? j : values_in[p.off_vin + j];
  }
}
