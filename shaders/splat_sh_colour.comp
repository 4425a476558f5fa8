#version 450
// View-dependent colour from degree-1 spherical harmonics, one Gaussian per invocation (ratbody::SplatShColourOp;
// reference kernels_ref/splat_sh.hpp): u = (X − C)/|X − C|, colour_c = max(0, base_c − C1 u_y s[3c] + C1 u_z s[3c+1]
// − C1 u_x s[3c+2]) (3DGS's basis order and clamp).
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufM { float means[]; };
layout(std430, binding = 1) readonly buffer BufB { float base_colour[]; };
layout(std430, binding = 2) readonly buffer BufS { float sh1[]; };
layout(std430, binding = 3) writeonly buffer BufC { float colour[]; };

layout(push_constant) uniform Params {
  float cx, cy, cz;
  uint n, off_means, off_base, off_sh, off_col, base;
} p;

const float C1 = 0.4886025119029199;

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const uint m = p.off_means + 3u * i;
  const vec3 d = vec3(means[m], means[m + 1u], means[m + 2u]) - vec3(p.cx, p.cy, p.cz);
  const vec3 u = d / length(d);
  const vec3 Y = vec3(-C1 * u.y, C1 * u.z, -C1 * u.x);
  for (uint c = 0u; c < 3u; ++c) {
    const uint s = p.off_sh + 9u * i + 3u * c;
    const float raw = base_colour[p.off_base + 3u * i + c] + dot(Y, vec3(sh1[s], sh1[s + 1u], sh1[s + 2u]));
    colour[p.off_col + 3u * i + c] = max(raw, 0.0);
  }
}
