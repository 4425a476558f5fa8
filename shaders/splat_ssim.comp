#version 450
// Per pixel, from the blurred maps (splat_ssim_blur): SSIM and |x − y| summed over the three channels (per_pixel,
// planar: [0][q] = Σ|x − y|, [1][q] = Σ S; summed by reduce_cols) and the partials a, b, c of S with respect to μx,
// G⋆x², G⋆xy (reference kernels_ref/splat_ssim.hpp), 9 per pixel.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufM { float maps[]; };  // 15 per pixel
layout(std430, binding = 1) readonly buffer BufX { float image[]; };
layout(std430, binding = 2) readonly buffer BufY { float target[]; };
layout(std430, binding = 3) writeonly buffer BufP { float partial[]; };  // 9 per pixel
layout(std430, binding = 4) writeonly buffer BufS { float per_pixel[]; };

layout(push_constant) uniform Params {
  uint width, height, off_x, off_y, off_out;
  float lam, inv_n;
  uint base;
} p;

void main() {
  const uint np = p.width * p.height;
  const uint q = p.base + gl_GlobalInvocationID.x;
  if (q >= np) return;
  const float C1 = 0.0001, C2 = 0.0009;
  float l1 = 0.0, ssim = 0.0;
  for (uint ch = 0u; ch < 3u; ++ch) {
    const uint m = 15u * q + 5u * ch;
    const float mx = maps[m], my = maps[m + 1u];
    const float sx = maps[m + 2u] - mx * mx, sy = maps[m + 3u] - my * my, sxy = maps[m + 4u] - mx * my;
    const float A1 = 2.0 * mx * my + C1, A2 = 2.0 * sxy + C2, B1 = mx * mx + my * my + C1, B2 = sx + sy + C2;
    const float S = A1 * A2 / (B1 * B2);
    ssim += S;
    l1 += abs(image[p.off_x + 3u * q + ch] - target[p.off_y + 3u * q + ch]);
    const float dmu = 2.0 * my * A2 / (B1 * B2) - 2.0 * mx * S / B1, dsx = -S / B2, dsxy = 2.0 * A1 / (B1 * B2);
    partial[9u * q + 3u * ch] = dmu - 2.0 * mx * dsx - my * dsxy;
    partial[9u * q + 3u * ch + 1u] = dsx;
    partial[9u * q + 3u * ch + 2u] = dsxy;
  }
  per_pixel[q] = l1;
  per_pixel[np + q] = ssim;
}
