#version 450
#extension GL_EXT_control_flow_attributes : require
// Front-to-back blending (ratbody::SplatRasterizeOp; reference kernels_ref/splat_rasterize.hpp): one workgroup of 64
// invocations per 16 × 16 tile, four pixels each (column c, rows r, r + 4, r + 8, r + 12), so that one read of a
// record from shared memory serves four pixels. The tile's list is read in batches of 64 records. One dispatch walks
// the entries [k0, k1) of every tile's list (limits.glsl: a batch costs 1 + its entries loop iterations); between
// dispatches the state lives in the outputs: image = C (no background yet), final_T = T, negated once the pixel has
// stopped, last. The final dispatch adds T·background and writes T.
layout(local_size_x = 64) in;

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

shared vec4 s_a[64];   // u v a b
shared vec4 s_b[64];   // c opacity r g
shared float s_c[64];  // b (blue)
shared uint s_done;

void main() {
  const uint tx = gl_WorkGroupID.x, ty = gl_WorkGroupID.y;
  const uint li = gl_LocalInvocationIndex;
  const uint t = ty * p.tiles_x + tx;
  const uint start = ranges[p.off_ranges + 2u * t], end = ranges[p.off_ranges + 2u * t + 1u];
  const uint lo = min(end, start + p.k0), hi = min(end, start + p.k1);

  float T[4];
  vec3 C[4];
  uint last[4], q[4];
  bool done[4], inside[4];
  vec2 pix[4];
  uint ndone = 0u;
  [[unroll]] for (uint k = 0u; k < 4u; ++k) {
    const uint px = tx * 16u + (li & 15u), py = ty * 16u + (li >> 4u) + 4u * k;
    inside[k] = px < p.width && py < p.height;
    q[k] = py * p.width + px;
    pix[k] = vec2(float(px), float(py));
    T[k] = 1.0;
    C[k] = vec3(0.0);
    last[k] = 0u;
    done[k] = !inside[k];
    if (inside[k] && p.first == 0u) {
      const float st = final_T[p.off_T + q[k]];
      done[k] = st < 0.0;
      T[k] = abs(st);
      const uint o = p.off_image + 3u * q[k];
      C[k] = vec3(image[o], image[o + 1u], image[o + 2u]);
      last[k] = last_c[p.off_last + q[k]];
    }
    ndone += done[k] ? 1u : 0u;
  }

  for (uint b0 = lo; b0 < hi; b0 += 64u) {
    if (li == 0u) s_done = 0u;
    barrier();
    if (ndone == 4u) atomicAdd(s_done, 1u);  // a count (integers): the same value whatever the order
    const uint s = b0 + li;
    if (s < hi) {
      const uint g = sorted_gaussian[p.off_sg + s];
      const uint r = p.off_proj4 + 3u * g;
      s_a[li] = proj[r];
      s_b[li] = proj[r + 1u];
      s_c[li] = proj[r + 2u].x;
    }
    barrier();
    if (s_done == 64u) break;
    const uint cnt = min(64u, hi - b0);
    for (uint j = 0u; j < cnt && ndone < 4u; ++j) {
      const vec4 A = s_a[j], B = s_b[j];
      const vec3 col = vec3(B.z, B.w, s_c[j]);
      [[unroll]] for (uint k = 0u; k < 4u; ++k) {
        if (done[k]) continue;
        const vec2 d = A.xy - pix[k];
        const float power = -0.5 * (A.z * d.x * d.x + B.x * d.y * d.y) - A.w * d.x * d.y;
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
  [[unroll]] for (uint k = 0u; k < 4u; ++k) {
    if (!inside[k]) continue;
    const uint o = p.off_image + 3u * q[k];
    vec3 c = C[k];
    if (p.final_pass != 0u) {
      c += T[k] * vec3(p.bg_r, p.bg_g, p.bg_b);
      final_T[p.off_T + q[k]] = T[k];
    } else {
      final_T[p.off_T + q[k]] = done[k] ? -T[k] : T[k];
    }
    image[o] = c.x;
    image[o + 1u] = c.y;
    image[o + 2u] = c.z;
    last_c[p.off_last + q[k]] = last[k];
  }
}
