#version 450
// The backward of splat_sh_colour, one Gaussian per invocation (reference kernels_ref/splat_sh.hpp,
// splat_sh_colour_backward): ∂L/∂base and ∂L/∂sh1 written (0 for a channel clamped at 0, as 3DGS), the view
// direction's part of ∂L/∂means, (I − u uᵀ)/r · ∂L/∂u, added to d_means (the projection backward's). Each
// invocation owns its Gaussian's entries: no atomics.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufM { float means[]; };
layout(std430, binding = 1) readonly buffer BufB { float base_colour[]; };
layout(std430, binding = 2) readonly buffer BufS { float sh1[]; };
layout(std430, binding = 3) readonly buffer BufG { float d_colour[]; };
layout(std430, binding = 4) writeonly buffer BufDB { float d_base[]; };
layout(std430, binding = 5) writeonly buffer BufDS { float d_sh1[]; };
layout(std430, binding = 6) buffer BufDM { float d_means[]; };

layout(push_constant) uniform Params {
  float cx, cy, cz;
  uint n, off_means, off_base, off_sh, off_dcol, off_dbase, off_dsh, off_dm, base;
} p;

const float C1 = 0.4886025119029199;

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const uint m = p.off_means + 3u * i;
  const vec3 d = vec3(means[m], means[m + 1u], means[m + 2u]) - vec3(p.cx, p.cy, p.cz);
  const float r = length(d);
  const vec3 u = d / r;
  const vec3 Y = vec3(-C1 * u.y, C1 * u.z, -C1 * u.x);
  vec3 du = vec3(0.0);
  for (uint c = 0u; c < 3u; ++c) {
    const uint s = p.off_sh + 9u * i + 3u * c;
    const vec3 sc = vec3(sh1[s], sh1[s + 1u], sh1[s + 2u]);
    const float raw = base_colour[p.off_base + 3u * i + c] + dot(Y, sc);
    const float g = raw < 0.0 ? 0.0 : d_colour[p.off_dcol + 3u * i + c];
    d_base[p.off_dbase + 3u * i + c] = g;
    const uint ds = p.off_dsh + 9u * i + 3u * c;
    d_sh1[ds] = g * Y.x;
    d_sh1[ds + 1u] = g * Y.y;
    d_sh1[ds + 2u] = g * Y.z;
    du += g * C1 * vec3(-sc.z, -sc.x, sc.y);
  }
  const vec3 dX = (du - u * dot(u, du)) / r;
  const uint o = p.off_dm + 3u * i;
  d_means[o] += dX.x;
  d_means[o + 1u] += dX.y;
  d_means[o + 2u] += dX.z;
}
