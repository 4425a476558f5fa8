#version 450
#extension GL_EXT_control_flow_attributes : require
// One separable pass of SSIM's 11 × 11 Gaussian window with zero padding (ratbody::SplatSsimOp; reference
// kernels_ref/splat_ssim.hpp): CH values per pixel blurred along rows (VERTICAL 0) or columns, four consecutive
// pixels of the line per invocation, so that each of the 14 loaded taps serves up to four outputs (lavapipe pays per
// load). MODE 0 makes the 15 maps (x, y, x², y², xy per channel) from image and target on the fly; MODE 1 blurs a
// buffer of CH values per pixel.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint MODE = 0u;
layout(constant_id = 2) const uint CH = 15u;
layout(constant_id = 3) const uint VERTICAL = 0u;

layout(std430, binding = 0) readonly buffer BufA { float a_in[]; };  // image (MODE 0) or maps
layout(std430, binding = 1) readonly buffer BufB { float target[]; };
layout(std430, binding = 2) writeonly buffer BufO { float out_maps[]; };

layout(push_constant) uniform Params {
  uint width, height, off_x, off_y, off_out;
  float lam, inv_n;
  uint base;
} p;

#include "splat_ssim_window.glsl"

void main() {
  const uint item = p.base + gl_GlobalInvocationID.x;
  uint x0, y0;
  if (VERTICAL == 0u) {
    const uint gx = (p.width + 3u) / 4u;
    if (item >= gx * p.height) return;
    y0 = item / gx;
    x0 = 4u * (item - y0 * gx);
  } else {
    const uint gy = (p.height + 3u) / 4u;
    if (item >= gy * p.width) return;
    const uint row_group = item / p.width;
    x0 = item - row_group * p.width;
    y0 = 4u * row_group;
  }
  float acc[4][15];
  [[unroll]] for (uint o = 0u; o < 4u; ++o)
    [[unroll]] for (uint c = 0u; c < 15u; ++c) acc[o][c] = 0.0;
  [[unroll]] for (int t = -5; t <= 8; ++t) {
    const int xx = VERTICAL != 0u ? int(x0) : int(x0) + t, yy = VERTICAL != 0u ? int(y0) + t : int(y0);
    if (xx < 0 || yy < 0 || xx >= int(p.width) || yy >= int(p.height)) continue;
    const uint r = uint(yy) * p.width + uint(xx);
    float v[15];
    if (MODE == 0u) {
      [[unroll]] for (uint ch = 0u; ch < 3u; ++ch) {
        const float a = a_in[p.off_x + 3u * r + ch], b = target[p.off_y + 3u * r + ch];
        v[5u * ch] = a;
        v[5u * ch + 1u] = b;
        v[5u * ch + 2u] = a * a;
        v[5u * ch + 3u] = b * b;
        v[5u * ch + 4u] = a * b;
      }
    } else {
      [[unroll]] for (uint c = 0u; c < 15u; ++c) v[c] = c < CH ? a_in[CH * r + c] : 0.0;
    }
    [[unroll]] for (int o = 0; o < 4; ++o) {
      const int k = t - o;
      if (k < -5 || k > 5) continue;
      const float w = ssim_w(k);
      [[unroll]] for (uint c = 0u; c < 15u; ++c) acc[o][c] += w * v[c];
    }
  }
  [[unroll]] for (uint o = 0u; o < 4u; ++o) {
    const uint x = VERTICAL != 0u ? x0 : x0 + o, y = VERTICAL != 0u ? y0 + o : y0;
    if (x >= p.width || y >= p.height) continue;
    const uint q = y * p.width + x;
    [[unroll]] for (uint c = 0u; c < 15u; ++c)
      if (c < CH) out_maps[CH * q + c] = acc[o][c];
  }
}
