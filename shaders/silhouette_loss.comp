#version 450
// L_s, pass 1 (ratbody::SilhouetteLossOp): one invocation per (frame, point), the views in order: the distance
// transform sampled at the point's projection and its gradient through the camera, summed over the views that
// see the point in front. Reference: kernels_ref/silhouette_loss.hpp, silhouette_point_sums (same formulas,
// same order; the camera record's layout is described there). shaders/silhouette_loss_reduce.comp sums per frame.
layout(local_size_x_id = 0) in;

layout(std430, binding = 0) readonly buffer BufC { vec4 cam[]; };     // frames × views × 7
layout(std430, binding = 1) readonly buffer BufD { float dt[]; };     // distance transforms
layout(std430, binding = 2) readonly buffer BufX { float x[]; };      // frames × n × 3
layout(std430, binding = 3) writeonly buffer BufS { vec2 sums[]; };   // frames × n: Σ D, count
layout(std430, binding = 4) writeonly buffer BufG { float grad[]; };  // frames × n × 3 (unscaled)

layout(push_constant) uniform Params {
  uint frames, n, views, off_cam4, off_dt, off_x, off_g, row0;
} p;

void main() {
  const uint g_id = p.row0 + gl_GlobalInvocationID.x;
  if (g_id >= p.frames * p.n) return;
  const uint b = g_id / p.n;
  const uint ox = p.off_x + 3u * g_id;
  const vec3 X = vec3(x[ox], x[ox + 1u], x[ox + 2u]);
  float sum = 0.0, count = 0.0;
  vec3 g = vec3(0.0);
  for (uint v = 0u; v < p.views; ++v) {
    const uint c = p.off_cam4 + (b * p.views + v) * 7u;
    const vec4 c5 = cam[c + 5u];
    const uint W = floatBitsToUint(c5.z), H = floatBitsToUint(c5.w);
    if (W == 0u) continue;
    const vec4 r0 = cam[c], r1 = cam[c + 1u], r2v = cam[c + 2u];
    const float xc0 = r0.x * X.x + r0.y * X.y + r0.z * X.z + r0.w;
    const float xc1 = r1.x * X.x + r1.y * X.y + r1.z * X.z + r1.w;
    const float z = r2v.x * X.x + r2v.y * X.y + r2v.z * X.z + r2v.w;
    if (!(z > 1.0)) continue;
    const vec4 c3 = cam[c + 3u], c4 = cam[c + 4u];
    const float fxl = c3.x, skew = c3.y, cx = c3.z, cy = c3.w, fyl = c4.x, k1 = c4.y, k2 = c4.z, k3 = c4.w;
    const float p1 = c5.x, p2 = c5.y;
    const float px = xc0 / z, py = xc1 / z, r2 = px * px + py * py;
    const float radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const float xd = px * radial + 2.0 * p1 * px * py + p2 * (r2 + 2.0 * px * px);
    const float yd = py * radial + p1 * (r2 + 2.0 * py * py) + 2.0 * p2 * px * py;
    const float u = fxl * xd + skew * yd + cx, w = fyl * yd + cy;
    // Bilinear sample, clamped to the image, plus the distance beyond the border.
    const float cu = clamp(u, 0.0, float(W - 1u)), cw = clamp(w, 0.0, float(H - 1u));
    const uint x0 = min(uint(cu), W - 2u), y0 = min(uint(cw), H - 2u);
    const float fx = cu - float(x0), fy = cw - float(y0);
    const uint o = p.off_dt + floatBitsToUint(cam[c + 6u].x) + y0 * W + x0;
    const float d00 = dt[o], d10 = dt[o + 1u], d01 = dt[o + W], d11 = dt[o + W + 1u];
    float value = (1.0 - fy) * ((1.0 - fx) * d00 + fx * d10) + fy * ((1.0 - fx) * d01 + fx * d11);
    float gu = (1.0 - fy) * (d10 - d00) + fy * (d11 - d01);
    float gw = (1.0 - fx) * (d01 - d00) + fx * (d11 - d10);
    const float ou = u - cu, ow = w - cw;
    const float beyond = sqrt(ou * ou + ow * ow);
    if (beyond > 0.0) {
      value += beyond;
      if (ou != 0.0) gu = ou / beyond;
      if (ow != 0.0) gw = ow / beyond;
    }
    sum += value;
    count += 1.0;
    // Jᵀ ∇D: through K, the distortion, the division by z and R.
    const float dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
    const float e00 = radial + 2.0 * px * px * dradial + 2.0 * p1 * py + 6.0 * p2 * px;
    const float e01 = 2.0 * px * py * dradial + 2.0 * p1 * px + 2.0 * p2 * py;
    const float e11 = radial + 2.0 * py * py * dradial + 6.0 * p1 * py + 2.0 * p2 * px;
    const float gxd = fxl * gu, gyd = skew * gu + fyl * gw;
    const float gx = e00 * gxd + e01 * gyd, gy = e01 * gxd + e11 * gyd;
    const float gc0 = gx / z, gc1 = gy / z, gc2 = -(px * gx + py * gy) / z;
    g.x += r0.x * gc0 + r1.x * gc1 + r2v.x * gc2;
    g.y += r0.y * gc0 + r1.y * gc1 + r2v.y * gc2;
    g.z += r0.z * gc0 + r1.z * gc1 + r2v.z * gc2;
  }
  sums[g_id] = vec2(sum, count);
  const uint og = p.off_g + 3u * g_id;
  grad[og] = g.x;
  grad[og + 1u] = g.y;
  grad[og + 2u] = g.z;
}
