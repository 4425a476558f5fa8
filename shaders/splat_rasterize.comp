#version 450
#extension GL_EXT_control_flow_attributes : require
// Front-to-back blending (ratbody::SplatRasterizeOp; reference kernels_ref/splat_rasterize.hpp): one workgroup of 16
// invocations per 16 × 16 tile, one pixel column each (16 pixels), so that one read of a record from shared memory
// serves 16 pixels and the workgroup's barriers (coroutine switches on lavapipe) are few. The tile's list is read in
// batches of 64 records. One dispatch walks the entries [k0, k1) of every tile's list (limits.glsl: an entry costs up
// to 17 loop iterations if the driver keeps the pixel loop); between dispatches the state lives in the outputs:
// image = C (no background yet), final_T = T, negated once the pixel has stopped, last. The final dispatch adds
// T·background and writes T.
layout(local_size_x = 16) in;

layout(std430, binding = 0) readonly buffer BufP { vec4 proj[]; };
layout(std430, binding = 1) readonly buffer BufR { uint ranges[]; };
layout(std430, binding = 2) readonly buffer BufS { uint sorted_gaussian[]; };
layout(std430, binding = 3) buffer BufI { float image[]; };
layout(std430, binding = 4) buffer BufT { float final_T[]; };
layout(std430, binding = 5) buffer BufL { uint last_c[]; };

layout(push_constant) uniform Params {
  uint width, height, tiles_x, k0, k1, first, final_pass;
  float bg_r, bg_g, bg_b;
  uint off_image, off_T, off_last, off_proj4, off_ranges, off_sg;
} p;

const uint BATCH = 64u;
shared vec4 s_a[BATCH];   // u v a b
shared vec4 s_b[BATCH];   // c opacity r g
shared float s_c[BATCH];  // b (blue)
shared uint s_done;

float T[16];
vec3 C[16];
uint last[16];
bool done[16];

void main() {
  const uint tx = gl_WorkGroupID.x, ty = gl_WorkGroupID.y;
  const uint li = gl_LocalInvocationIndex;
  const uint t = ty * p.tiles_x + tx;
  const uint start = ranges[p.off_ranges + 2u * t], end = ranges[p.off_ranges + 2u * t + 1u];
  const uint lo = min(end, start + p.k0), hi = min(end, start + p.k1);
  const uint px = tx * 16u + li;
  const float fx = float(px), fy0 = float(ty * 16u);

  uint ndone = 0u;
  [[unroll]] for (uint k = 0u; k < 16u; ++k) {
    const uint py = ty * 16u + k;
    const bool inside = px < p.width && py < p.height;
    const uint q = py * p.width + px;
    T[k] = 1.0;
    C[k] = vec3(0.0);
    last[k] = 0u;
    done[k] = !inside;
    if (inside && p.first == 0u) {
      const float st = final_T[p.off_T + q];
      done[k] = st < 0.0;
      T[k] = abs(st);
      const uint o = p.off_image + 3u * q;
      C[k] = vec3(image[o], image[o + 1u], image[o + 2u]);
      last[k] = last_c[p.off_last + q];
    }
    ndone += done[k] ? 1u : 0u;
  }

  for (uint b0 = lo; b0 < hi; b0 += BATCH) {
    if (li == 0u) s_done = 0u;
    barrier();
    if (ndone == 16u) atomicAdd(s_done, 1u);  // a count (integers): the same value whatever the order
    const uint cnt = min(BATCH, hi - b0);
    for (uint r = li; r < cnt; r += 16u) {
      const uint g = sorted_gaussian[p.off_sg + b0 + r];
      const uint o = p.off_proj4 + 3u * g;
      s_a[r] = proj[o];
      s_b[r] = proj[o + 1u];
      s_c[r] = proj[o + 2u].x;
    }
    barrier();
    if (s_done == 16u) break;
    for (uint j = 0u; j < cnt && ndone < 16u; ++j) {
      const vec4 A = s_a[j], B = s_b[j];
      const vec3 col = vec3(B.z, B.w, s_c[j]);
      const float du = A.x - fx;
      [[unroll]] for (uint k = 0u; k < 16u; ++k) {
        if (done[k]) continue;
        const float dv = A.y - (fy0 + float(k));
        const float power = -0.5 * (A.z * du * du + B.x * dv * dv) - A.w * du * dv;
        if (power > 0.0 || power < -5.55) continue;  // below −5.55, α ≤ o e^power < 1/255 for o ≤ 1
        const float alpha = min(0.99, B.y * exp(power));
        if (alpha < 1.0 / 255.0) continue;
        const float next = T[k] * (1.0 - alpha);
        if (next < 1e-4) {
          done[k] = true;
          ndone += 1u;
          continue;
        }
        C[k] += col * (alpha * T[k]);
        T[k] = next;
        last[k] = b0 + j + 1u;
      }
    }
    barrier();
  }
  [[unroll]] for (uint k = 0u; k < 16u; ++k) {
    const uint py = ty * 16u + k;
    if (px >= p.width || py >= p.height) continue;
    const uint q = py * p.width + px;
    const uint o = p.off_image + 3u * q;
    vec3 c = C[k];
    if (p.final_pass != 0u) {
      c += T[k] * vec3(p.bg_r, p.bg_g, p.bg_b);
      final_T[p.off_T + q] = T[k];
    } else {
      final_T[p.off_T + q] = done[k] ? -T[k] : T[k];
    }
    image[o] = c.x;
    image[o + 1u] = c.y;
    image[o + 2u] = c.z;
    last_c[p.off_last + q] = last[k];
  }
}
