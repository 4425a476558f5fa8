#version 450
// Densification's compaction by a scan, one invocation per flag entry j of 2n (ratbody::SplatCompactOp; reference
// kernels_ref/splat_compact.hpp): entry j < n is row j's survival, entry n + i row i's child; with flags[j] = 1 it
// writes out row offsets[j] (the exclusive scan of the flags) from row j mod n: a survivor as it is, a child as its
// parent plus delta (has_delta) or zeros (zero_children). Every output row has exactly one writer: no atomics.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufS { float src[]; };
layout(std430, binding = 1) readonly buffer BufF { uint flags[]; };
layout(std430, binding = 2) readonly buffer BufO { uint offsets[]; };
layout(std430, binding = 3) readonly buffer BufD { float delta[]; };
layout(std430, binding = 4) writeonly buffer BufX { float dst[]; };

layout(push_constant) uniform Params {
  uint n, cols, zero_children, has_delta, off_src, off_flags, off_offsets, off_delta, off_dst, base;
} p;

void main() {
  const uint j = p.base + gl_GlobalInvocationID.x;
  if (j >= 2u * p.n || flags[p.off_flags + j] == 0u) return;
  const bool child = j >= p.n;
  const uint r = child ? j - p.n : j;
  const uint out0 = p.off_dst + offsets[p.off_offsets + j] * p.cols;
  const uint in0 = p.off_src + r * p.cols;
  for (uint c = 0u; c < p.cols; ++c) {
    float v = src[in0 + c];
    if (child && p.zero_children != 0u) v = 0.0;
    else if (child && p.has_delta != 0u) v += delta[p.off_delta + r * p.cols + c];
    dst[out0 + c] = v;
  }
}
