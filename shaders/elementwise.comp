#version 450
// y = f(a[, b]) element by element; OP as in ratbody::EwOp. Reference: kernels_ref/elementwise.cpp.
// With VEC4 each invocation handles four consecutive elements with one vec4 load per operand (on
// lavapipe a load instruction costs about the same for 1 or 4 floats); the host picks VEC4 when the
// length and every offset are multiples of 4.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint OP = 0;
layout(constant_id = 2) const bool VEC4 = false;

layout(std430, binding = 0) readonly buffer BufA { vec4 a4[]; };
layout(std430, binding = 1) readonly buffer BufB { vec4 b4[]; };
layout(std430, binding = 2) buffer BufY { vec4 y4[]; };

layout(push_constant) uniform Params {
  uint n, off_a, off_b, off_y;  // elements
  float alpha;
  uint base;  // first element (VEC4: first vec4) of this dispatch
} p;

const float kSqrt2OverPi = 0.7978845608028654;

float tanh_safe(float u) {
  // tanh through exp overflows for large |u| on some drivers; tanh(9) is 1 in float32.
  return tanh(clamp(u, -9.0, 9.0));
}

float f(float x, float b) {
  if (OP == 0u) return x + p.alpha * b;
  if (OP == 1u) return x * b;
  if (OP == 2u) return p.alpha * x;
  if (OP == 3u) return max(x, 0.0);
  if (OP == 4u) return x > 0.0 ? b : 0.0;
  const float t = tanh_safe(kSqrt2OverPi * (x + 0.044715 * x * x * x));
  if (OP == 5u) return 0.5 * x * (1.0 + t);
  return b * (0.5 * (1.0 + t) + 0.5 * x * (1.0 - t * t) * kSqrt2OverPi * (1.0 + 0.134145 * x * x));
}

bool binary() { return OP == 0u || OP == 1u || OP == 4u || OP == 6u; }

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (VEC4) {
    if (i >= p.n / 4) return;
    const vec4 x = a4[p.off_a / 4 + i];
    const vec4 b = binary() ? b4[p.off_b / 4 + i] : vec4(0.0);
    y4[p.off_y / 4 + i] = vec4(f(x.x, b.x), f(x.y, b.y), f(x.z, b.z), f(x.w, b.w));
  } else {
    if (i >= p.n) return;
    const uint ia = p.off_a + i, ib = p.off_b + i, iy = p.off_y + i;
    const float b = binary() ? b4[ib >> 2][ib & 3u] : 0.0;
    y4[iy >> 2][iy & 3u] = f(a4[ia >> 2][ia & 3u], b);
  }
}
