#version 450
// One AdamW step per element (formulas: ratbody::AdamWOp). Reference: kernels_ref/adamw.hpp.
// The bias corrections 1 - b^t come from the host (computed in double).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) buffer BufP { float param[]; };
layout(std430, binding = 1) readonly buffer BufG { float grad[]; };
layout(std430, binding = 2) buffer BufM { float m[]; };
layout(std430, binding = 3) buffer BufV { float v[]; };

layout(push_constant) uniform Params {
  uint n, off_p, off_g, off_m, off_v, base;  // base: first element of this dispatch
  float lr, beta1, beta2, eps, weight_decay, bc1, bc2;
} p;

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const float g = grad[p.off_g + i];
  const float mi = p.beta1 * m[p.off_m + i] + (1.0 - p.beta1) * g;
  const float vi = p.beta2 * v[p.off_v + i] + (1.0 - p.beta2) * g * g;
  m[p.off_m + i] = mi;
  v[p.off_v + i] = vi;
  param[p.off_p + i] = param[p.off_p + i] * (1.0 - p.lr * p.weight_decay) -
                       p.lr * (mi / p.bc1) / (sqrt(vi / p.bc2) + p.eps);
}
