#version 450
// Sinusoidal positional features (ratbody::PositionalEncodingOp), one invocation per (row, l, i): the sin and cos
// of 2^l π φ̂_i of the row's token into the destination's columns 2 (l E + i) and + 1 after `column`.
// Reference: kernels_ref/positional_encoding.hpp (the same reduction of the angle to [−π, π]).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufP { float phi[]; };  // tokens × E
layout(std430, binding = 1) writeonly buffer BufY { float y[]; };   // rows × stride

layout(push_constant) uniform Params {
  uint tokens, E, L, rows, stride, column, off_phi, off_y, row0;
} p;

void main() {
  const uint g_id = p.row0 + gl_GlobalInvocationID.x;
  const uint per_row = p.L * p.E;
  if (g_id >= p.rows * per_row) return;
  const uint r = g_id / per_row, k = g_id - r * per_row;  // k = l E + i
  const uint l = k / p.E, i = k - l * p.E;
  const float a = ldexp(phi[p.off_phi + (r % p.tokens) * p.E + i], int(l));
  const float red = a - 2.0 * roundEven(0.5 * a);
  const float angle = 3.14159265358979323846 * red;
  const uint o = p.off_y + r * p.stride + p.column + 2u * k;
  y[o] = sin(angle);
  y[o + 1u] = cos(angle);
}
