#version 450
// The gradient of L_p per point: the sum of the contributions (from shaders/position_consistency.comp) of the
// terms that read the point, in the order of its users list (ratbody::PositionConsistencyOp), one invocation
// per (frame, point), no atomics. Reference: kernels_ref/position_consistency.hpp, position_consistency_gather.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufO { uint user_offset[]; };  // n + 1
layout(std430, binding = 1) readonly buffer BufU { uint users[]; };        // 4 j + role
layout(std430, binding = 2) readonly buffer BufT { vec4 terms[]; };        // frames × n × 4
layout(std430, binding = 3) writeonly buffer BufG { float grad[]; };       // frames × n × 3

layout(push_constant) uniform Params {
  uint frames, n, off_offset, off_users, off_g, row0;
} p;

void main() {
  const uint g_id = p.row0 + gl_GlobalInvocationID.x;
  if (g_id >= p.frames * p.n) return;
  const uint b = g_id / p.n, i = g_id - b * p.n;
  vec3 s = vec3(0.0);
  const uint e0 = user_offset[p.off_offset + i], e1 = user_offset[p.off_offset + i + 1u];
  for (uint e = e0; e < e1; ++e) s += terms[4u * b * p.n + users[p.off_users + e]].xyz;
  const uint o = p.off_g + 3u * g_id;
  grad[o] = s.x;
  grad[o + 1u] = s.y;
  grad[o + 2u] = s.z;
}
