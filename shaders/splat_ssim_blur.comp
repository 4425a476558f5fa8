#version 450
#extension GL_EXT_control_flow_attributes : require
// One separable pass of SSIM's 11 × 11 Gaussian window with zero padding (ratbody::SplatSsimOp; reference
// kernels_ref/splat_ssim.hpp): one pixel per invocation, CH values per pixel blurred along rows (VERTICAL 0) or
// columns. MODE 0 makes the 15 maps (x, y, x², y², xy per channel) from image and target on the fly; MODE 1 blurs
// a buffer of CH values per pixel.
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
  float acc[15];  // a local array, every index a constant after unrolling
  const uint q = p.base + gl_GlobalInvocationID.x;
  if (q >= p.width * p.height) return;
  const int x = int(q % p.width), y = int(q / p.width);
  [[unroll]] for (uint c = 0u; c < 15u; ++c) acc[c] = 0.0;
  [[unroll]] for (int k = -5; k <= 5; ++k) {
    const int xx = VERTICAL != 0u ? x : x + k, yy = VERTICAL != 0u ? y + k : y;
    if (xx < 0 || yy < 0 || xx >= int(p.width) || yy >= int(p.height)) continue;
    const uint r = uint(yy) * p.width + uint(xx);
    const float w = ssim_w(k);
    if (MODE == 0u) {
      [[unroll]] for (uint ch = 0u; ch < 3u; ++ch) {
        const float a = a_in[p.off_x + 3u * r + ch], b = target[p.off_y + 3u * r + ch];
        acc[5u * ch] += w * a;
        acc[5u * ch + 1u] += w * b;
        acc[5u * ch + 2u] += w * a * a;
        acc[5u * ch + 3u] += w * b * b;
        acc[5u * ch + 4u] += w * a * b;
      }
    } else {
      [[unroll]] for (uint c = 0u; c < 15u; ++c)
        if (c < CH) acc[c] += w * a_in[CH * r + c];
    }
  }
  [[unroll]] for (uint c = 0u; c < 15u; ++c)
    if (c < CH) out_maps[CH * q + c] = acc[c];
}
