#version 450
// C[b] = alpha * op(A[b]) op(B[b]) + beta * C[b] (+ bias), float32, row-major. Reference: kernels_ref/gemm.cpp.
//
// Register blocking without shared memory. A workgroup owns TM rows and LX*TN columns of C; each
// invocation keeps a TM x TN block of accumulators in registers. The rows depend only on the workgroup
// id, so every load of A is the same address for all invocations: on lavapipe (SIMD across invocations)
// it becomes one scalar load and a broadcast, on a GPU a broadcast from cache. Loads of B are
// consecutive across invocations (coalesced). Each output is summed by one invocation in k order, so
// results are bitwise reproducible.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint TM = 8;        // rows per workgroup
layout(constant_id = 2) const uint TN = 2;        // columns per invocation (strided by LX)
layout(constant_id = 3) const bool TRANS_A = false;
layout(constant_id = 4) const bool TRANS_B = false;

layout(std430, binding = 0) readonly buffer BufA { float A[]; };
layout(std430, binding = 1) readonly buffer BufB { float B[]; };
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

void main() {
  const uint LX = gl_WorkGroupSize.x;
  const uint batch = gl_WorkGroupID.z;
  const uint m0 = p.row0 + gl_WorkGroupID.y * TM;
  const uint n0 = gl_WorkGroupID.x * LX * TN + gl_LocalInvocationID.x;
  const uint a0 = p.off_a + batch * p.stride_a;
  const uint b0 = p.off_b + batch * p.stride_b;

  // Clamp the rows and columns read so that edge tiles load valid memory; the stores are guarded.
  uint rows[TM];
  for (uint i = 0; i < TM; ++i) rows[i] = min(m0 + i, p.M - 1);
  uint cols[TN];
  for (uint j = 0; j < TN; ++j) cols[j] = min(n0 + j * LX, p.N - 1);

  float acc[TM * TN];
  for (uint i = 0; i < TM * TN; ++i) acc[i] = 0.0;

  for (uint k = 0; k < p.K; ++k) {
    float av[TM];
    for (uint i = 0; i < TM; ++i) av[i] = TRANS_A ? A[a0 + k * p.lda + rows[i]] : A[a0 + rows[i] * p.lda + k];
    float bv[TN];
    for (uint j = 0; j < TN; ++j) bv[j] = TRANS_B ? B[b0 + cols[j] * p.ldb + k] : B[b0 + k * p.ldb + cols[j]];
    for (uint i = 0; i < TM; ++i)
      for (uint j = 0; j < TN; ++j) acc[i * TN + j] = fma(av[i], bv[j], acc[i * TN + j]);
  }

  const uint c0 = p.off_c + batch * p.stride_c;
  for (uint i = 0; i < TM; ++i) {
    const uint m = m0 + i;
    if (m >= p.M) break;
    for (uint j = 0; j < TN; ++j) {
      const uint n = n0 + j * LX;
      if (n >= p.N) break;
      float v = p.alpha * acc[i * TN + j];
      const uint idx = c0 + m * p.ldc + n;
      if ((p.flags & 2u) != 0u) v += p.beta * C[idx];  // beta == 0 never reads C
      if ((p.flags & 1u) != 0u) v += bias[p.off_bias + n];
      C[idx] = v;
    }
  }
}
