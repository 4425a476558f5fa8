// The camera push constants of splat_project and splat_project_backward (src/backend/vk_backend.cpp,
// SplatCameraPush): R row-major, t, intrinsics, near plane and the Jacobian clamp's interval of x/z (lo_x, hi_x) and
// y/z (lo_y, hi_y), the full image's (SplatCamera::clamp_range_x / _y in include/ratbody/ops.hpp).
#define SPLAT_CAMERA_FIELDS \
  float R0, R1, R2, R3, R4, R5, R6, R7, R8, t0, t1, t2, fx, fy, cx, cy, near_z, lo_x, hi_x, lo_y, hi_y;

// R as a GLSL matrix (column-major: column j holds R[.][j]); use after the push-constant block `p`.
#define SPLAT_R() mat3(p.R0, p.R3, p.R6, p.R1, p.R4, p.R7, p.R2, p.R5, p.R8)
