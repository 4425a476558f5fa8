#version 450
// Exclusive scan of 32-bit words in chunks of p.chunk per invocation (ratbody::SplatScanOp; reference
// kernels_ref/splat_sort.hpp, splat_scan). PHASE 0: the sum of each chunk into out[chunk]. PHASE 1: with the
// chunks' exclusive offsets in `partial`, out[off_out + j] for every j of the chunk, and out[off_out + n] (the
// total) from the last chunk. Values are in[index[j]] when p.indexed.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint PHASE = 0u;

layout(std430, binding = 0) readonly buffer BufI { uint in_words[]; };
layout(std430, binding = 1) readonly buffer BufX { uint index_words[]; };
layout(std430, binding = 2) readonly buffer BufP { uint partial[]; };
layout(std430, binding = 3) buffer BufO { uint out_words[]; };

layout(push_constant) uniform Params {
  uint n, chunk, off_in, off_index, off_out, indexed, base;
} p;

uint value(uint j) {
  return p.indexed != 0u ? in_words[p.off_in + index_words[p.off_index + j]] : in_words[p.off_in + j];
}

void main() {
  const uint c = p.base + gl_GlobalInvocationID.x;
  const uint j0 = c * p.chunk;
  if (j0 >= p.n) return;
  const uint j1 = min(p.n, j0 + p.chunk);
  if (PHASE == 0u) {
    uint s = 0u;
    for (uint j = j0; j < j1; ++j) s += value(j);
    out_words[p.off_out + c] = s;
  } else {
    uint s = partial[c];
    for (uint j = j0; j < j1; ++j) {
      out_words[p.off_out + j] = s;
      s += value(j);
    }
    if (j1 == p.n) out_words[p.off_out + p.n] = s;
  }
}
