#version 450
// The backward of splat_project, one Gaussian per invocation (reference kernels_ref/splat_project.hpp,
// splat_project_backward): from the 2D gradient record (mean2d, conic, opacity, colour) through the conic's
// inverse, Σ' = J V Jᵀ, V = R Σ Rᵀ, the clamped Jacobian and the projection, to ∂L/∂means, ∂L/∂covs (the
// off-diagonal parameters carry both entries), ∂L/∂opacity, ∂L/∂colour. Culled Gaussians (count 0) get zeros.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufM { float means[]; };
layout(std430, binding = 1) readonly buffer BufC { float covs[]; };
layout(std430, binding = 2) readonly buffer BufN { uint count[]; };
layout(std430, binding = 3) readonly buffer BufG { vec4 grad2d[]; };
layout(std430, binding = 4) writeonly buffer BufDM { float d_means[]; };
layout(std430, binding = 5) writeonly buffer BufDC { float d_covs[]; };
layout(std430, binding = 6) writeonly buffer BufDO { float d_opacity[]; };
layout(std430, binding = 7) writeonly buffer BufDK { float d_colour[]; };

#include "splat_camera.glsl"
layout(push_constant) uniform Params {
  SPLAT_CAMERA_FIELDS
  uint n, off_means, off_covs, off_count, off_g4, off_dm, off_dc, off_do, off_dcol, base;
} p;

void main() {
  const uint i = p.base + gl_GlobalInvocationID.x;
  if (i >= p.n) return;
  const vec4 G0 = grad2d[p.off_g4 + 3u * i], G1 = grad2d[p.off_g4 + 3u * i + 1u], G2 = grad2d[p.off_g4 + 3u * i + 2u];
  const bool live = count[p.off_count + i] != 0u;
  d_opacity[p.off_do + i] = live ? G1.y : 0.0;
  d_colour[p.off_dcol + 3u * i] = live ? G1.z : 0.0;
  d_colour[p.off_dcol + 3u * i + 1u] = live ? G1.w : 0.0;
  d_colour[p.off_dcol + 3u * i + 2u] = live ? G2.x : 0.0;
  vec3 dX = vec3(0.0);
  float dS[6] = float[6](0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
  if (live) {
    const uint m = p.off_means + 3u * i, c = p.off_covs + 6u * i;
    const vec3 X = vec3(means[m], means[m + 1u], means[m + 2u]);
    const mat3 S = mat3(covs[c], covs[c + 1u], covs[c + 2u], covs[c + 1u], covs[c + 3u], covs[c + 4u], covs[c + 2u],
                        covs[c + 4u], covs[c + 5u]);
    const mat3 R = SPLAT_R();
    const vec3 x = R * X + vec3(p.t0, p.t1, p.t2);
    const float z = x.z;
    const float rx = x.x / z, ry = x.y / z;
    const bool clamp_x = rx < p.lo_x || rx > p.hi_x, clamp_y = ry < p.lo_y || ry > p.hi_y;
    const float tx = z * clamp(rx, p.lo_x, p.hi_x), ty = z * clamp(ry, p.lo_y, p.hi_y);
    // J as a 3 × 2 GLSL matrix: column r = row r of the 2 × 3 Jacobian.
    const mat2x3 J = mat2x3(vec3(p.fx / z, 0.0, -p.fx * tx / (z * z)), vec3(0.0, p.fy / z, -p.fy * ty / (z * z)));
    const mat3 V = R * S * transpose(R);
    const mat2 C2 = transpose(J) * V * J + mat2(0.3, 0.0, 0.0, 0.3);
    const float det = C2[0][0] * C2[1][1] - C2[0][1] * C2[0][1];
    const mat2 Ci = mat2(C2[1][1], -C2[0][1], -C2[0][1], C2[0][0]) / det;
    const mat2 Gc = mat2(G0.z, 0.5 * G0.w, 0.5 * G0.w, G1.x);
    const mat2 D = -(Ci * Gc * Ci);
    // dV = Jᵀ D J (3 × 3), dJ = 2 D J V (2 × 3); in GLSL's transposed form: J here is the math Jᵀ.
    const mat3 dV = J * D * transpose(J);
    const mat2x3 dJt = 2.0 * V * J * D;  // column r = row r of the math dJ
    const mat3 dSm = transpose(R) * dV * R;
    dS[0] = dSm[0][0];
    dS[1] = dSm[1][0] + dSm[0][1];
    dS[2] = dSm[2][0] + dSm[0][2];
    dS[3] = dSm[1][1];
    dS[4] = dSm[2][1] + dSm[1][2];
    dS[5] = dSm[2][2];
    vec3 dx = vec3(G0.x * p.fx / z, G0.y * p.fy / z, -G0.x * p.fx * x.x / (z * z) - G0.y * p.fy * x.y / (z * z));
    dx.z += -dJt[0][0] * p.fx / (z * z) - dJt[1][1] * p.fy / (z * z);
    if (clamp_x) {
      dx.z += dJt[0][2] * p.fx * tx / (z * z * z);
    } else {
      dx.x += -dJt[0][2] * p.fx / (z * z);
      dx.z += dJt[0][2] * 2.0 * p.fx * x.x / (z * z * z);
    }
    if (clamp_y) {
      dx.z += dJt[1][2] * p.fy * ty / (z * z * z);
    } else {
      dx.y += -dJt[1][2] * p.fy / (z * z);
      dx.z += dJt[1][2] * 2.0 * p.fy * x.y / (z * z * z);
    }
    dX = transpose(R) * dx;
  }
  d_means[p.off_dm + 3u * i] = dX.x;
  d_means[p.off_dm + 3u * i + 1u] = dX.y;
  d_means[p.off_dm + 3u * i + 2u] = dX.z;
  for (uint k = 0u; k < 6u; ++k) d_covs[p.off_dc + 6u * i + k] = dS[k];
}
