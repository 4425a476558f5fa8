#version 450
// y = f(a[, b]) element by element; OP as in ratbody::EwOp. Reference: kernels_ref/elementwise.cpp.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint OP = 0;

layout(std430, binding = 0) readonly buffer BufA { float a[]; };
layout(std430, binding = 1) readonly buffer BufB { float b[]; };
layout(std430, binding = 2) buffer BufY { float y[]; };

layout(push_constant) uniform Params {
  uint n, off_a, off_b, off_y;
  float alpha;
  uint base;  // first element of this dispatch
} p;

const float kSqrt2OverPi = 0.7978845608028654;

float tanh_safe(float u) {
  // tanh through exp overflows for large |u| on some drivers; tanh(9) is 1 in float32.
  return tanh(clamp(u, -9.0, 9.0));
}

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const float x = a[p.off_a + i];
  float v;
  if (OP == 0u) v = x + p.alpha * b[p.off_b + i];
  else if (OP == 1u) v = x * b[p.off_b + i];
  else if (OP == 2u) v = p.alpha * x;
  else if (OP == 3u) v = max(x, 0.0);
  else if (OP == 4u) v = x > 0.0 ? b[p.off_b + i] : 0.0;
  else if (OP == 5u) v = 0.5 * x * (1.0 + tanh_safe(kSqrt2OverPi * (x + 0.044715 * x * x * x)));
  else {
    const float t = tanh_safe(kSqrt2OverPi * (x + 0.044715 * x * x * x));
    v = b[p.off_b + i] * (0.5 * (1.0 + t) + 0.5 * x * (1.0 - t * t) * kSqrt2OverPi * (1.0 + 0.134145 * x * x));
  }
  y[p.off_y + i] = v;
}
