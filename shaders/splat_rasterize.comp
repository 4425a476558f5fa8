#version 450
// Front-to-back blending, one workgroup of 16 × 16 invocations per tile, one pixel each (ratbody::SplatRasterizeOp;
// reference kernels_ref/splat_rasterize.hpp). The tile's list is read in batches of 256 records into shared memory.
// One dispatch walks the entries [k0, k1) of every tile's list (limits.glsl: a batch costs 1 + its entries loop
// iterations); between dispatches the state lives in the outputs: image = C (no background yet), final_T = T, negated
// once the pixel has stopped, last. The final dispatch adds T·background and writes T.
layout(local_size_x = 16, local_size_y = 16) in;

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

shared vec4 s_a[256];   // u v a b
shared vec4 s_b[256];   // c opacity r g
shared float s_c[256];  // b (blue)
shared uint s_done;

void main() {
  const uint tx = gl_WorkGroupID.x, ty = gl_WorkGroupID.y;
  const uint px = tx * 16u + gl_LocalInvocationID.x, py = ty * 16u + gl_LocalInvocationID.y;
  const uint li = gl_LocalInvocationIndex;
  const bool inside = px < p.width && py < p.height;
  const uint q = py * p.width + px;
  const uint t = ty * p.tiles_x + tx;
  const uint start = ranges[p.off_ranges + 2u * t], end = ranges[p.off_ranges + 2u * t + 1u];
  const uint lo = min(end, start + p.k0), hi = min(end, start + p.k1);

  float T = 1.0;
  vec3 C = vec3(0.0);
  uint last = 0u;
  bool done = !inside;
  if (inside && p.first == 0u) {
    const float st = final_T[p.off_T + q];
    done = st < 0.0;
    T = abs(st);
    const uint o = p.off_image + 3u * q;
    C = vec3(image[o], image[o + 1u], image[o + 2u]);
    last = last_c[p.off_last + q];
  }
  const vec2 pix = vec2(float(px), float(py));

  for (uint b0 = lo; b0 < hi; b0 += 256u) {
    if (li == 0u) s_done = 0u;
    barrier();
    if (done) atomicAdd(s_done, 1u);  // a count (integers): the same value whatever the order
    const uint s = b0 + li;
    if (s < hi) {
      const uint g = sorted_gaussian[p.off_sg + s];
      const uint r = p.off_proj4 + 3u * g;
      s_a[li] = proj[r];
      s_b[li] = proj[r + 1u];
      s_c[li] = proj[r + 2u].x;
    }
    barrier();
    if (s_done == 256u) break;
    const uint cnt = min(256u, hi - b0);
    for (uint j = 0u; j < cnt && !done; ++j) {
      const vec4 A = s_a[j], B = s_b[j];
      const vec2 d = A.xy - pix;
      const float power = -0.5 * (A.z * d.x * d.x + B.x * d.y * d.y) - A.w * d.x * d.y;
      if (power > 0.0) continue;
      const float alpha = min(0.99, B.y * exp(power));
      if (alpha < 1.0 / 255.0) continue;
      const float next = T * (1.0 - alpha);
      if (next < 1e-4) {
        done = true;
        break;
      }
      C += vec3(B.z, B.w, s_c[j]) * (alpha * T);
      T = next;
      last = b0 + j + 1u;
    }
    barrier();
  }
  if (!inside) return;
  const uint o = p.off_image + 3u * q;
  if (p.final_pass != 0u) {
    C += T * vec3(p.bg_r, p.bg_g, p.bg_b);
    final_T[p.off_T + q] = T;
  } else {
    final_T[p.off_T + q] = done ? -T : T;
  }
  image[o] = C.x;
  image[o + 1u] = C.y;
  image[o + 2u] = C.z;
  last_c[p.off_last + q] = last;
}
