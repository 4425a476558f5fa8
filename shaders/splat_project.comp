#version 450
// EWA projection of one Gaussian per invocation (ratbody::SplatProjectOp; reference kernels_ref/splat_project.hpp):
// camera-space mean, clamped Jacobian, 2D covariance with the 0.3 low-pass, conic, opacity-aware tile box.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufM { float means[]; };
layout(std430, binding = 1) readonly buffer BufC { float covs[]; };
layout(std430, binding = 2) readonly buffer BufO { float opacity[]; };
layout(std430, binding = 3) readonly buffer BufK { float colour[]; };
layout(std430, binding = 4) writeonly buffer BufP { vec4 proj[]; };
layout(std430, binding = 5) writeonly buffer BufR { uvec4 rect[]; };
layout(std430, binding = 6) writeonly buffer BufY { uint key[]; };
layout(std430, binding = 7) writeonly buffer BufN { uint count[]; };

#include "splat_camera.glsl"
// 128 bytes (Vulkan's guaranteed minimum): tiles_xy = tiles_x | tiles_y << 16 (at most 1024 tiles a side).
layout(push_constant) uniform Params {
  SPLAT_CAMERA_FIELDS
  uint n, tiles_xy, off_means, off_covs, off_op, off_col, off_proj4, off_rect4, off_key, off_count, base;
} p;

int tile_of(float c, int lim) { return int(floor(clamp(c / 16.0, -1.0, float(lim) + 1.0))); }

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const uint pr = p.off_proj4 + 3u * i;
  proj[pr] = vec4(0.0);
  proj[pr + 1u] = vec4(0.0);
  proj[pr + 2u] = vec4(0.0);
  rect[p.off_rect4 + i] = uvec4(0u);
  key[p.off_key + i] = 0xffffffffu;
  count[p.off_count + i] = 0u;

  const uint m = p.off_means + 3u * i, c = p.off_covs + 6u * i;
  const vec3 X = vec3(means[m], means[m + 1u], means[m + 2u]);
  const mat3 S = mat3(covs[c], covs[c + 1u], covs[c + 2u], covs[c + 1u], covs[c + 3u], covs[c + 4u], covs[c + 2u],
                      covs[c + 4u], covs[c + 5u]);
  const float o = opacity[p.off_op + i];
  const mat3 R = SPLAT_R();
  const vec3 x = R * X + vec3(p.t0, p.t1, p.t2);
  const float z = x.z;
  if (!(z >= p.near_z)) return;
  const float tx = z * clamp(x.x / z, p.lo_x, p.hi_x), ty = z * clamp(x.y / z, p.lo_y, p.hi_y);
  // J as a 3 × 2 GLSL matrix (columns = rows of the math's 2 × 3 J).
  const vec3 J0 = vec3(p.fx / z, 0.0, -p.fx * tx / (z * z)), J1 = vec3(0.0, p.fy / z, -p.fy * ty / (z * z));
  const mat3 V = R * S * transpose(R);
  const vec3 VJ0 = V * J0, VJ1 = V * J1;
  const float a = dot(J0, VJ0) + 0.3, b = dot(J0, VJ1), cc = dot(J1, VJ1) + 0.3;
  const float det = a * cc - b * b;
  if (!(det > 0.0)) return;
  if (!(255.0 * o > 1.0)) return;
  const float k2 = 2.0 * log(255.0 * o);
  const float u = p.fx * x.x / z + p.cx, v = p.fy * x.y / z + p.cy;
  const float ru = sqrt(k2 * a), rv = sqrt(k2 * cc);
  const int TX = int(p.tiles_xy & 0xffffu), TY = int(p.tiles_xy >> 16);
  const int x0 = clamp(tile_of(u - ru, TX), 0, TX), x1 = clamp(tile_of(u + ru, TX) + 1, 0, TX);
  const int y0 = clamp(tile_of(v - rv, TY), 0, TY), y1 = clamp(tile_of(v + rv, TY) + 1, 0, TY);
  if (x1 <= x0 || y1 <= y0) return;
  const uint k = p.off_col + 3u * i;
  proj[pr] = vec4(u, v, cc / det, -b / det);
  proj[pr + 1u] = vec4(a / det, o, colour[k], colour[k + 1u]);
  proj[pr + 2u] = vec4(colour[k + 2u], z, 0.0, 0.0);
  rect[p.off_rect4 + i] = uvec4(uint(x0), uint(y0), uint(x1), uint(y1));
  key[p.off_key + i] = floatBitsToUint(z);
  count[p.off_count + i] = uint((x1 - x0) * (y1 - y0));
}
