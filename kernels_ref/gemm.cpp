#include "kernels_ref/gemm.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include "kernels_ref/parallel.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define RATBODY_GEMM_AVX2 1
#endif

namespace ratbody::ref {
namespace {

// The product is blocked the usual way (Goto/BLIS): op(A) and op(B) are copied into zero-padded panels
// of MR rows and NR = 16 columns, and a register tile of MR x NR sums runs down a shared k-range. MR is the
// tile kernel's: 6 (plain C++, AVX2) or 14 (AVX-512), chosen at run time.
//   - Sums are float over at most KC = 512 consecutive k (the width of every layer in the model, so most
//     products are one block), and the block sums of longer products (the weight gradients, K = rows) add
//     up in double; alpha, beta and bias are applied in double, as in the plain formula.
//   - Each task owns a block of C (one batch entry, up to MC rows, up to NC columns) and computes it in
//     the same order whichever thread runs it: results do not depend on the thread count.
constexpr uint32_t NR = 16, MC = 96, NC = 256, KC = 512, kMaxMR = 14;

// Element (r, c) of a row-major matrix read straight (p[r * rs + c], cs = 1) or transposed (p[r + c * cs], rs = 1).
struct Mat {
  const float* p;
  size_t rs, cs;
};

// Rows [r0, r0 + rows) x columns [k0, k0 + kc) of m into panels of W rows, zero-padded to a multiple of W:
// panel p holds, for each column k in turn, its W rows (out[p * W * kc + k * W + i]). op(A) is packed by
// rows (MR), op(B) transposed (its columns, NR).
template <uint32_t W>
void pack(const Mat& m, uint32_t r0, uint32_t rows, uint32_t k0, uint32_t kc, float* out) {
  for (uint32_t p = 0; p < rows; p += W, out += size_t(W) * kc) {
    const uint32_t w = std::min(W, rows - p);
    const float* base = m.p + (r0 + p) * m.rs + k0 * m.cs;
    if (m.rs == 1 && w == W) {  // the W rows of a column are adjacent: one run of W floats per column
      for (uint32_t k = 0; k < kc; ++k) std::memcpy(out + k * W, base + k * m.cs, W * sizeof(float));  // inlined: fixed size
    } else if (m.rs == 1) {
      for (uint32_t k = 0; k < kc; ++k)
        for (uint32_t i = 0; i < W; ++i) out[k * W + i] = i < w ? base[k * m.cs + i] : 0.0f;
    } else {  // a row's columns are adjacent (cs = 1): read the w rows side by side, as w streams
      const float* row[W];
      for (uint32_t i = 0; i < W; ++i) row[i] = base + std::min(i, w - 1) * m.rs;
      if (w == W) {
        for (uint32_t k = 0; k < kc; ++k)
          for (uint32_t i = 0; i < W; ++i) out[k * W + i] = row[i][k];
      } else {
        for (uint32_t k = 0; k < kc; ++k)
          for (uint32_t i = 0; i < W; ++i) out[k * W + i] = i < w ? row[i][k] : 0.0f;
      }
    }
  }
}

// tile[i][j] = sum_k a[k][i] * b[k][j] over kc packed k-steps.
template <uint32_t MR>
void tile_plain(uint32_t kc, const float* a, const float* b, float* tile) {
  float t[MR][NR] = {};
  for (uint32_t k = 0; k < kc; ++k, a += MR, b += NR)
    for (uint32_t i = 0; i < MR; ++i)
      for (uint32_t j = 0; j < NR; ++j) t[i][j] += a[i] * b[j];
  std::copy(&t[0][0], &t[0][0] + MR * NR, tile);
}

#ifdef RATBODY_GEMM_AVX2
// The same sums with fused multiply-adds, chosen at run time so that the library still runs on any x86-64:
// AVX2 with 6 x 16 (12 accumulators in registers), AVX-512 with 14 x 16. Both run one fused chain per
// element in k order, so they give the same bytes; fused rounding makes the last bits differ from tile_plain.
__attribute__((target("avx2,fma"))) void tile_avx2(uint32_t kc, const float* a, const float* b, float* tile) {
  constexpr uint32_t MR = 6;
  __m256 t[MR][2];
  for (uint32_t i = 0; i < MR; ++i) t[i][0] = t[i][1] = _mm256_setzero_ps();
  for (uint32_t k = 0; k < kc; ++k, a += MR, b += NR) {
    const __m256 b0 = _mm256_loadu_ps(b), b1 = _mm256_loadu_ps(b + 8);
#pragma GCC unroll 6
    for (uint32_t i = 0; i < MR; ++i) {
      const __m256 ai = _mm256_broadcast_ss(a + i);
      t[i][0] = _mm256_fmadd_ps(ai, b0, t[i][0]);
      t[i][1] = _mm256_fmadd_ps(ai, b1, t[i][1]);
    }
  }
  for (uint32_t i = 0; i < MR; ++i) {
    _mm256_storeu_ps(tile + i * NR, t[i][0]);
    _mm256_storeu_ps(tile + i * NR + 8, t[i][1]);
  }
}
#endif

#ifdef RATBODY_GEMM_AVX2
__attribute__((target("avx512f"))) void tile_avx512(uint32_t kc, const float* a, const float* b, float* tile) {
  constexpr uint32_t MR = 14;
  __m512 t[MR];
  for (uint32_t i = 0; i < MR; ++i) t[i] = _mm512_setzero_ps();
  for (uint32_t k = 0; k < kc; ++k, a += MR, b += NR) {
    const __m512 bk = _mm512_loadu_ps(b);
#pragma GCC unroll 14
    for (uint32_t i = 0; i < MR; ++i) t[i] = _mm512_fmadd_ps(_mm512_set1_ps(a[i]), bk, t[i]);
  }
  for (uint32_t i = 0; i < MR; ++i) _mm512_storeu_ps(tile + i * NR, t[i]);
}
#endif

struct Kernel {
  uint32_t mr;
  void (*tile)(uint32_t kc, const float* a, const float* b, float* tile);
  void (*pack_a)(const Mat& m, uint32_t r0, uint32_t rows, uint32_t k0, uint32_t kc, float* out);
};

Kernel kernel() {
#ifdef RATBODY_GEMM_AVX2
  if (__builtin_cpu_supports("avx512f")) return {14, tile_avx512, pack<14>};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return {6, tile_avx2, pack<6>};
#endif
  return {6, tile_plain<6>, pack<6>};
}

uint32_t ceil_to(uint32_t x, uint32_t m) { return (x + m - 1) / m * m; }

}  // namespace

void gemm(const GemmOp& op, std::span<const float> a, std::span<const float> b, std::span<float> c,
          std::span<const float> bias) {
  static const Kernel kern = kernel();
  const uint32_t MR = kern.mr;
  // Row blocks of equal size (a multiple of MR), so that a few blocks still share the threads evenly.
  const uint32_t mblocks = std::max(1u, (op.M + MC - 1) / MC), nblocks = std::max(1u, (op.N + NC - 1) / NC);
  const uint32_t mc_max = ceil_to((op.M + mblocks - 1) / mblocks, MR), nc_max = ceil_to((op.N + nblocks - 1) / nblocks, NR);
  const uint32_t kblocks = std::max(1u, (op.K + KC - 1) / KC);
  const size_t tasks = size_t(op.batch) * mblocks * nblocks;
  // Small products are not worth waking the pool (about 10 us).
  auto run = [&](size_t n, const auto& fn) {
    if (op.flops() < 2e5)
      for (size_t t = 0; t < n; ++t) fn(t);
    else
      parallel_for(n, fn);
  };

  // op(B) packed once for every batch entry and k-block (all columns), shared by the row blocks' tasks.
  const uint32_t panels = (op.N + NR - 1) / NR;
  const size_t pb_entry = size_t(panels) * NR * op.K;
  thread_local std::vector<float> pb_all;
  pb_all.resize(op.batch * pb_entry);
  float* const pb = pb_all.data();
  run(size_t(op.batch) * kblocks, [&](size_t t) {
    const uint32_t s = uint32_t(t / kblocks), k0 = uint32_t(t % kblocks) * KC, kc = std::min(KC, op.K - k0);
    const Mat Bt{b.data() + s * op.stride_b, op.trans_b ? size_t(op.ldb) : 1, op.trans_b ? 1 : size_t(op.ldb)};
    pack<NR>(Bt, 0, op.N, k0, kc, pb + s * pb_entry + size_t(panels) * NR * k0);
  });

  auto task = [&](size_t t) {
    const uint32_t s = uint32_t(t / (size_t(mblocks) * nblocks)), ib = uint32_t(t / nblocks % mblocks), jb = uint32_t(t % nblocks);
    const uint32_t i0 = ib * mc_max, j0 = jb * nc_max;
    if (i0 >= op.M || j0 >= op.N) return;
    const uint32_t mc = std::min(mc_max, op.M - i0), nc = std::min(nc_max, op.N - j0);
    // op(A) by rows (i, k), packed here; op(B) by columns (j, k), packed above.
    const Mat A{a.data() + s * op.stride_a, op.trans_a ? 1 : size_t(op.lda), op.trans_a ? size_t(op.lda) : 1};
    float* C = c.data() + s * op.stride_c;

    thread_local std::vector<float> pa;
    thread_local std::vector<double> sum;
    pa.resize(size_t(ceil_to(mc, MR)) * std::min(op.K, KC));
    if (kblocks > 1) sum.assign(size_t(mc) * nc, 0.0);
    float tile[kMaxMR * NR];

    // C[i][j0 .. j0 + n) = alpha v + beta C + bias, in double; branches outside the loop so it vectorises.
    auto store = [&](uint32_t i, uint32_t j, uint32_t n, auto v) {
      float* ci = C + size_t(i) * op.ldc + j;
      const float* bj = bias.empty() ? nullptr : bias.data() + j;
      const double alpha = op.alpha, beta = op.beta;
      if (beta == 0.0 && !bj)  // beta == 0: C is not read (it may hold NaN)
        for (uint32_t x = 0; x < n; ++x) ci[x] = static_cast<float>(alpha * v[x]);
      else if (beta == 0.0)
        for (uint32_t x = 0; x < n; ++x) ci[x] = static_cast<float>(alpha * v[x] + bj[x]);
      else
        for (uint32_t x = 0; x < n; ++x) ci[x] = static_cast<float>(alpha * v[x] + beta * ci[x] + (bj ? bj[x] : 0.0));
    };

    for (uint32_t kb = 0; kb < kblocks; ++kb) {
      const uint32_t k0 = kb * KC, kc = std::min(KC, op.K - k0);
      kern.pack_a(A, i0, mc, k0, kc, pa.data());
      const float* pbk = pb + s * pb_entry + size_t(panels) * NR * k0 + size_t(j0) * kc;  // panel j0 / NR
      for (uint32_t q = 0; q < nc; q += NR)
        for (uint32_t p = 0; p < mc; p += MR) {
          kern.tile(kc, pa.data() + size_t(p) * kc, pbk + size_t(q) * kc, tile);
          const uint32_t mi = std::min(MR, mc - p), nj = std::min(NR, nc - q);
          for (uint32_t i = 0; i < mi; ++i) {
            const float* ti = tile + i * NR;
            if (kblocks == 1) {
              store(i0 + p + i, j0 + q, nj, ti);
            } else {
              double* si = sum.data() + size_t(p + i) * nc + q;
              for (uint32_t j = 0; j < nj; ++j) si[j] += ti[j];
            }
          }
        }
    }
    if (kblocks > 1)
      for (uint32_t i = 0; i < mc; ++i) store(i0 + i, j0, nc, sum.data() + size_t(i) * nc);
  };

  run(tasks, task);
}

}  // namespace ratbody::ref
