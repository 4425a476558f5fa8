#version 450
#extension GL_EXT_control_flow_attributes : require
// The backward of splat_rasterize (reference kernels_ref/splat_rasterize.hpp, splat_rasterize_backward): one
// workgroup of 16 invocations per tile, one pixel column each (16 pixels), walking the tile's list back to front
// from the largest `last` of its pixels, in batches of SUB records. For each intersection every invocation sums its
// column's gradients in order (rows 0 … 15), and a fixed tree over the 16 invocations in shared memory (8, 4, 2, 1)
// gives the intersection's slot: the same sums in the same order on every run, no atomics on floats. Few invocations
// with many pixels each keep the barriers (coroutine switches on lavapipe) per intersection low. Slots are zeroed by
// the host first (those past every pixel's last stay 0). One dispatch walks the entries [top − k1, top − k0) of each
// tile, top = the tile's largest last; the per-pixel state (T, the colour behind) lives in `state` between them.
layout(local_size_x = 16) in;

layout(std430, binding = 0) readonly buffer BufP { vec4 proj[]; };
layout(std430, binding = 1) readonly buffer BufR { uint ranges[]; };
layout(std430, binding = 2) readonly buffer BufS { uint sorted_gaussian[]; };
layout(std430, binding = 3) readonly buffer BufT { float final_T[]; };
layout(std430, binding = 4) readonly buffer BufL { uint last_c[]; };
layout(std430, binding = 5) readonly buffer BufD { float d_image[]; };
layout(std430, binding = 6) writeonly buffer BufG { vec4 slots[]; };
layout(std430, binding = 7) buffer BufX { vec4 state[]; };  // per pixel: T, colour behind

layout(push_constant) uniform Params {
  uint width, height, tiles_x, k0, k1, first;
  float bg_r, bg_g, bg_b;
  uint off_T, off_last, off_d, off_proj4, off_ranges, off_sg, off_slots4;
} p;

const uint SUB = 32u;  // records per batch (and per tree)
shared vec4 s_a[SUB];
shared vec4 s_b[SUB];
shared float s_c[SUB];
shared vec4 red[SUB * 3u][16];
shared uint s_top;

float T[16], TN[16];
vec3 acc[16], g[16];
uint last[16];

void main() {
  const uint tx = gl_WorkGroupID.x, ty = gl_WorkGroupID.y;
  const uint li = gl_LocalInvocationIndex;
  const uint t = ty * p.tiles_x + tx;
  const uint start = ranges[p.off_ranges + 2u * t];
  const vec3 bg = vec3(p.bg_r, p.bg_g, p.bg_b);
  const uint px = tx * 16u + li;
  const float fx = float(px);

  uint my_top = 0u;
  [[unroll]] for (uint k = 0u; k < 16u; ++k) {
    const uint py = ty * 16u + k;
    const bool inside = px < p.width && py < p.height;
    const uint q = inside ? py * p.width + px : 0u;
    last[k] = inside ? last_c[p.off_last + q] : 0u;
    TN[k] = inside ? final_T[p.off_T + q] : 1.0;
    g[k] = inside ? vec3(d_image[p.off_d + 3u * q], d_image[p.off_d + 3u * q + 1u], d_image[p.off_d + 3u * q + 2u]) : vec3(0.0);
    if (p.first != 0u || !inside) {
      T[k] = TN[k];
      acc[k] = vec3(0.0);
    } else {
      const vec4 st = state[q];
      T[k] = st.x;
      acc[k] = st.yzw;
    }
    my_top = max(my_top, last[k]);
  }
  if (li == 0u) s_top = 0u;
  barrier();
  atomicMax(s_top, my_top);  // a maximum (integers): the same value whatever the order
  barrier();
  const uint top = s_top;
  // This dispatch: positions [lo, hi), walked downwards.
  const uint hi = top > start + p.k0 ? top - p.k0 : start;
  const uint lo = hi > start + (p.k1 - p.k0) ? hi - (p.k1 - p.k0) : start;
  const float fy0 = float(ty * 16u);

  for (uint cur = hi; cur > lo;) {
    const uint cnt = min(SUB, cur - lo), base = cur - cnt;
    barrier();
    for (uint r = li; r < cnt; r += 16u) {
      const uint gi = sorted_gaussian[p.off_sg + base + r];
      const uint o = p.off_proj4 + 3u * gi;
      s_a[r] = proj[o];
      s_b[r] = proj[o + 1u];
      s_c[r] = proj[o + 2u].x;
    }
    barrier();
    for (uint j = 0u; j < SUB; ++j) {
      vec4 ga = vec4(0.0), gb = vec4(0.0), gc = vec4(0.0);
      if (j < cnt) {
        const uint idx = cnt - 1u - j, s = base + idx;
        const vec4 A = s_a[idx], B = s_b[idx];
        const vec3 col = vec3(B.z, B.w, s_c[idx]);
        const float du = A.x - fx;
        [[unroll]] for (uint k = 0u; k < 16u; ++k) {
          if (s >= last[k]) continue;
          const float dv = A.y - (fy0 + float(k));
          const float power = -0.5 * (A.z * du * du + B.x * dv * dv) - A.w * du * dv;
          if (power > 0.0 || power < -5.55) continue;  // below −5.55, α ≤ o e^power < 1/255 for o ≤ 1
          const float e = exp(power), alpha = min(0.99, B.y * e);
          if (alpha < 1.0 / 255.0) continue;
          T[k] = T[k] / (1.0 - alpha);
          const vec3 dc = alpha * T[k] * g[k];
          const float d_alpha = dot(g[k], T[k] * (col - acc[k]) - TN[k] * bg / (1.0 - alpha));
          acc[k] = alpha * col + (1.0 - alpha) * acc[k];
          float d_op = 0.0;
          vec2 d_mean = vec2(0.0);
          vec3 d_conic = vec3(0.0);
          if (B.y * e < 0.99) {
            const float d_power = alpha * d_alpha;
            d_op = e * d_alpha;
            d_mean = -d_power * vec2(A.z * du + A.w * dv, A.w * du + B.x * dv);
            d_conic = d_power * vec3(-0.5 * du * du, -du * dv, -0.5 * dv * dv);
          }
          ga += vec4(d_mean, d_conic.x, d_conic.y);
          gb += vec4(d_conic.z, d_op, dc.x, dc.y);
          gc += vec4(dc.z, 0.0, 0.0, 0.0);
        }
      }
      red[3u * j][li] = ga;
      red[3u * j + 1u][li] = gb;
      red[3u * j + 2u][li] = gc;
    }
    barrier();
    [[unroll]] for (uint w = 8u; w > 0u; w >>= 1u) {
      if (li < w) {
        for (uint v = 0u; v < SUB * 3u; ++v) red[v][li] += red[v][li + w];
      }
      barrier();
    }
    for (uint v = li; v < 3u * cnt; v += 16u) {
      const uint j = v / 3u;
      slots[p.off_slots4 + 3u * (base + cnt - 1u - j) + v % 3u] = red[v][0];
    }
    cur = base;
  }
  [[unroll]] for (uint k = 0u; k < 16u; ++k) {
    const uint py = ty * 16u + k;
    if (px < p.width && py < p.height) state[py * p.width + px] = vec4(T[k], acc[k]);
  }
}
