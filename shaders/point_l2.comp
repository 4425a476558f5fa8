#version 450
// Per-point Euclidean distance between predicted and target 3D points, masked, and its gradient scaled by
// `scale` (ratbody::PointL2Op; the masked mean L_3D = sum dist / count uses scale = 1 / count).
// Reference: kernels_ref/point_l2.hpp. Points are packed xyz (3 floats each).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufP { float pred[]; };
layout(std430, binding = 1) readonly buffer BufT { float target[]; };
layout(std430, binding = 2) readonly buffer BufM { float mask[]; };
layout(std430, binding = 3) buffer BufD { float dist[]; };
layout(std430, binding = 4) buffer BufG { float grad[]; };

layout(push_constant) uniform Params {
  uint n, off_p, off_t, off_m, off_d, off_g, row0;
  float scale;
} p;

void main() {
  const uint i = p.row0 + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const vec3 a = vec3(pred[p.off_p + 3 * i], pred[p.off_p + 3 * i + 1], pred[p.off_p + 3 * i + 2]);
  const vec3 b = vec3(target[p.off_t + 3 * i], target[p.off_t + 3 * i + 1], target[p.off_t + 3 * i + 2]);
  const vec3 e = a - b;
  const float d = length(e);
  const bool on = mask[p.off_m + i] != 0.0;
  dist[p.off_d + i] = on ? d : 0.0;
  const vec3 g = on && d > 0.0 ? e * (p.scale / d) : vec3(0.0);  // the gradient of |x| at 0 is taken as 0
  grad[p.off_g + 3 * i] = g.x;
  grad[p.off_g + 3 * i + 1] = g.y;
  grad[p.off_g + 3 * i + 2] = g.z;
}
