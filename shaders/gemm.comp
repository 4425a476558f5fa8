#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_shuffle : require
#include "limits.glsl"
// C[b] = alpha * op(A[b]) op(B[b]) + beta * C[b] (+ bias), float32, row-major. Reference: kernels_ref/gemm.cpp.
//
// Register blocking, no shared memory. A workgroup owns TM rows and LX*TN*4 columns of C; each
// invocation keeps TM x TN vec4 accumulators (TM rows, 4*TN columns) in registers.
//
// Why vec4 loads: on lavapipe every storage-buffer load instruction becomes a loop over the SIMD lanes
// with a bounds check per lane, whatever the address pattern, so the cost is per load *instruction*;
// a vec4 load moves four values for about the price of one. The VEC4 path therefore loads 4 k-steps of
// A and B per instruction, and does 16*TM*TN multiply-adds per 4*TN + TM loads. It needs K, the leading
// dimensions, offsets and strides to be multiples of 4 (the host checks); otherwise the scalar path
// runs. Edge tiles clamp their reads (the host pads every buffer by 16 bytes) and guard their stores.
// Each output is summed by one invocation in k order: results are bitwise reproducible.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint TM = 8;        // rows per workgroup (a multiple of 4 for VEC4 with TRANS_A)
layout(constant_id = 2) const uint TN = 1;        // groups of 4 columns per invocation, strided by LX
layout(constant_id = 3) const bool TRANS_A = false;
layout(constant_id = 4) const bool TRANS_B = false;
layout(constant_id = 5) const bool VEC4 = false;
// SHARE_A (VEC4, non-transposed A, the workgroup is one subgroup): lane l loads the vec4 of A for k-step
// k4 + l, and the lanes then pass them around with subgroupShuffle, so one load instruction fetches LX
// vec4s of each row instead of one. On lavapipe this removes most of the A loads' cost.
layout(constant_id = 6) const bool SHARE_A = false;

layout(std430, binding = 0) readonly buffer BufA { vec4 A4[]; };
layout(std430, binding = 1) readonly buffer BufB { vec4 B4[]; };
layout(std430, binding = 2) buffer BufC { float C[]; };
layout(std430, binding = 3) readonly buffer BufBias { float bias[]; };

layout(push_constant) uniform Params {
  uint M, N, K, lda, ldb, ldc;
  uint off_a, off_b, off_c, off_bias;  // element offsets of the operands in their buffers
  uint stride_a, stride_b, stride_c;   // batch strides
  float alpha, beta;
  uint flags;                          // bit 0: add bias; bit 1: read C (beta != 0)
  uint row0;                           // first row of this dispatch (dispatches are split at 65535 groups)
} p;

float a_at(uint i) { return A4[i >> 2][i & 3u]; }
float b_at(uint i) { return B4[i >> 2][i & 3u]; }

// Writes acc (a local of the calling function: arrays sized by specialization constants are neither
// passed to functions nor kept as globals, which lavapipe miscompiles or keeps in memory).
// acc[i * TN + j][c] is C[m0 + i, 4 * (n4 + j * LX) + c].
#define STORE_ACC()                                                          \
  {                                                                          \
    const uint c0 = p.off_c + batch * p.stride_c;                            \
    [[unroll]] for (uint i = 0; i < TM; ++i) {                                          \
      const uint m = m0 + i;                                                 \
      if (m >= p.M) break;                                                   \
      [[unroll]] for (uint j = 0; j < TN; ++j)                                          \
        [[unroll]] for (uint c = 0; c < 4; ++c) {                                       \
          const uint n = 4 * (n4 + j * LX) + c;                              \
          if (n >= p.N) break;                                               \
          float v = p.alpha * acc[i * TN + j][c];                            \
          const uint idx = c0 + m * p.ldc + n;                               \
          if ((p.flags & 2u) != 0u) v += p.beta * C[idx]; /* beta 0: no read */ \
          if ((p.flags & 1u) != 0u) v += bias[p.off_bias + n];               \
          C[idx] = v;                                                        \
        }                                                                    \
    }                                                                        \
  }

void gemm_vec4(uint m0, uint n4, uint batch) {
  const uint LX = gl_WorkGroupSize.x;
  const uint a0 = (p.off_a + batch * p.stride_a) >> 2, b0 = (p.off_b + batch * p.stride_b) >> 2;
  const uint lda4 = p.lda >> 2, ldb4 = p.ldb >> 2;
  const uint last_m4 = (p.M - 1) >> 2, last_n4 = (p.N - 1) >> 2;

  uint rows[TM];  // clamped rows (non-transposed A)
  [[unroll]] for (uint i = 0; i < TM; ++i) rows[i] = min(m0 + i, p.M - 1);
  uint cols4[TN];  // clamped column groups (non-transposed B)
  [[unroll]] for (uint j = 0; j < TN; ++j) cols4[j] = min(n4 + j * LX, last_n4);
  uint cols[TN * 4];  // clamped single columns (transposed B)
  [[unroll]] for (uint j = 0; j < TN; ++j)
    [[unroll]] for (uint c = 0; c < 4; ++c) cols[j * 4 + c] = min(4 * (n4 + j * LX) + c, p.N - 1);

  vec4 acc[TM * TN];
  [[unroll]] for (uint i = 0; i < TM * TN; ++i) acc[i] = vec4(0.0);
  vec4 shared_a[TM];  // SHARE_A: this lane's vec4 of each row, for k-steps k4 - k4 % LX + lane

  for (uint k4 = 0; k4 < p.K / 4; ++k4) {  // the host keeps K <= kMaxLoopIterations (limits.glsl)
    // a[i][kk] = op(A)[m0 + i, 4 k4 + kk]
    vec4 a[TM];
    if (SHARE_A) {
      const uint lane = k4 % LX;
      if (lane == 0u) {
        const uint kl = min(k4 + gl_SubgroupInvocationID, p.K / 4 - 1);
        [[unroll]] for (uint i = 0; i < TM; ++i) shared_a[i] = A4[a0 + rows[i] * lda4 + kl];
      }
      [[unroll]] for (uint i = 0; i < TM; ++i) a[i] = subgroupShuffle(shared_a[i], lane);
    } else if (!TRANS_A) {
      [[unroll]] for (uint i = 0; i < TM; ++i) a[i] = A4[a0 + rows[i] * lda4 + k4];
    } else {
      [[unroll]] for (uint kk = 0; kk < 4; ++kk)
        [[unroll]] for (uint i4 = 0; i4 < TM / 4; ++i4) {
          const vec4 v = A4[a0 + (4 * k4 + kk) * lda4 + min((m0 >> 2) + i4, last_m4)];
          [[unroll]] for (uint c = 0; c < 4; ++c) a[4 * i4 + c][kk] = v[c];
        }
    }
    // bt[j * 4 + c][kk] = op(B)[4 k4 + kk, column c of group j]   (transposed B only)
    vec4 bt[TN * 4];
    if (TRANS_B)
      [[unroll]] for (uint q = 0; q < TN * 4; ++q) bt[q] = B4[b0 + cols[q] * ldb4 + k4];
    [[unroll]] for (uint kk = 0; kk < 4; ++kk) {
      vec4 b[TN];
      [[unroll]] for (uint j = 0; j < TN; ++j)
        b[j] = TRANS_B ? vec4(bt[j * 4][kk], bt[j * 4 + 1][kk], bt[j * 4 + 2][kk], bt[j * 4 + 3][kk])
                       : B4[b0 + (4 * k4 + kk) * ldb4 + cols4[j]];
      [[unroll]] for (uint i = 0; i < TM; ++i)
        [[unroll]] for (uint j = 0; j < TN; ++j) acc[i * TN + j] = fma(vec4(a[i][kk]), b[j], acc[i * TN + j]);
    }
  }
  STORE_ACC();
}

void gemm_scalar(uint m0, uint n4, uint batch) {
  const uint LX = gl_WorkGroupSize.x;
  const uint a0 = p.off_a + batch * p.stride_a, b0 = p.off_b + batch * p.stride_b;
  uint rows[TM];
  [[unroll]] for (uint i = 0; i < TM; ++i) rows[i] = min(m0 + i, p.M - 1);
  uint cols[TN * 4];
  [[unroll]] for (uint j = 0; j < TN; ++j)
    [[unroll]] for (uint c = 0; c < 4; ++c) cols[j * 4 + c] = min(4 * (n4 + j * LX) + c, p.N - 1);

  vec4 acc[TM * TN];
  [[unroll]] for (uint i = 0; i < TM * TN; ++i) acc[i] = vec4(0.0);
  for (uint k = 0; k < p.K; ++k) {  // the host keeps K <= kMaxLoopIterations (limits.glsl)
    float a[TM];
    [[unroll]] for (uint i = 0; i < TM; ++i) a[i] = TRANS_A ? a_at(a0 + k * p.lda + rows[i]) : a_at(a0 + rows[i] * p.lda + k);
    [[unroll]] for (uint j = 0; j < TN; ++j) {
      vec4 b;
      [[unroll]] for (uint c = 0; c < 4; ++c) {
        const uint n = cols[j * 4 + c];
        b[c] = TRANS_B ? b_at(b0 + n * p.ldb + k) : b_at(b0 + k * p.ldb + n);
      }
      [[unroll]] for (uint i = 0; i < TM; ++i) acc[i * TN + j] = fma(vec4(a[i]), b, acc[i * TN + j]);
    }
  }
  STORE_ACC();
}

void main() {
  const uint batch = gl_WorkGroupID.z;
  const uint m0 = p.row0 + gl_WorkGroupID.y * TM;  // the same for the whole workgroup
  const uint n4 = gl_WorkGroupID.x * gl_WorkGroupSize.x * TN + gl_LocalInvocationID.x;
  if (VEC4)
    gemm_vec4(m0, n4, batch);
  else
    gemm_scalar(m0, n4, batch);
}
