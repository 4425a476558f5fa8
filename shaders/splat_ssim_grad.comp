#version 450
// ∂L/∂x per value from the blurred partials (reference kernels_ref/splat_ssim.hpp):
// λ sign(x − y)/N − (1 − λ)/N (G⋆a + 2 x G⋆b + y G⋆c).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufM { float blurred[]; };  // 9 per pixel
layout(std430, binding = 1) readonly buffer BufX { float image[]; };
layout(std430, binding = 2) readonly buffer BufY { float target[]; };
layout(std430, binding = 3) writeonly buffer BufD { float d_image[]; };

layout(push_constant) uniform Params {
  uint width, height, off_x, off_y, off_out;
  float lam, inv_n;
  uint base;
} p;

void main() {
  const uint q = p.base + gl_GlobalInvocationID.x;
  if (q >= p.width * p.height) return;
  for (uint ch = 0u; ch < 3u; ++ch) {
    const float x = image[p.off_x + 3u * q + ch], y = target[p.off_y + 3u * q + ch];
    const uint m = 9u * q + 3u * ch;
    const float dS = blurred[m] + 2.0 * x * blurred[m + 1u] + y * blurred[m + 2u];
    d_image[p.off_out + 3u * q + ch] = p.lam * sign(x - y) * p.inv_n - (1.0 - p.lam) * p.inv_n * dS;
  }
}
