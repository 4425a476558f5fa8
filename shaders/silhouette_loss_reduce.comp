#version 450
// L_s, pass 2 (ratbody::SilhouetteLossOp): one workgroup of 64 per frame sums the points' (Σ D, count) from
// shaders/silhouette_loss.comp — lane t the points t, t + 64, …, then a tree in shared memory — writes the
// frame's (sum, count) and divides the frame's gradient by the count. Reference: kernels_ref/silhouette_loss.hpp,
// silhouette_frame_sums (same order). The workgroup size is fixed: the order of the sums depends on it.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer BufS { vec2 sums[]; };  // frames × n
layout(std430, binding = 1) writeonly buffer BufL { float loss[]; }; // frames × 2
layout(std430, binding = 2) buffer BufG { float grad[]; };          // frames × n × 3, scaled in place

layout(push_constant) uniform Params {
  uint frames, n, off_l, off_g, frame0;
} p;

shared vec2 partial[64];

void main() {
  const uint b = p.frame0 + gl_WorkGroupID.x, t = gl_LocalInvocationID.x;
  if (b >= p.frames) return;  // uniform over the workgroup
  vec2 s = vec2(0.0);
  for (uint j = t; j < p.n; j += 64u) s += sums[b * p.n + j];
  partial[t] = s;
  barrier();
  for (uint w = 32u; w > 0u; w >>= 1u) {
    if (t < w) partial[t] += partial[t + w];
    barrier();
  }
  const vec2 total = partial[0];
  if (t == 0u) {
    loss[p.off_l + 2u * b] = total.x;
    loss[p.off_l + 2u * b + 1u] = total.y;
  }
  const uint o = p.off_g + 3u * b * p.n;
  for (uint i = t; i < 3u * p.n; i += 64u) grad[o + i] = total.y > 0.0 ? grad[o + i] / total.y : 0.0;
}
