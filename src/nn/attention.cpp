#include "ratbody/nn/attention.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ratbody::nn {
namespace {

// The rest of t from element `offset` on (a head's features of a chunk's first frame; gemm reads it with ld = d).
Tensor from(const Tensor& t, size_t offset) { return t.slice(offset, t.size() - offset); }

}  // namespace

MultiHeadAttention MultiHeadAttention::create(Backend& be, uint32_t d, uint32_t heads, uint64_t seed) {
  if (heads == 0 || d % heads != 0)
    throw std::invalid_argument("attention: d = " + std::to_string(d) + " is not a multiple of heads = " + std::to_string(heads));
  MultiHeadAttention a;
  a.d = d;
  a.heads = heads;
  a.q = Linear::create(be, d, d, seed);
  a.k = Linear::create(be, d, d, seed + 10);
  a.v = Linear::create(be, d, d, seed + 20);
  a.o = Linear::create(be, d, d, seed + 30);
  return a;
}

uint32_t MultiHeadAttention::frames_per_chunk(const AttentionShape& s) const {
  // One head's scores (and, in backward, their gradient) for a chunk stay within about 256 KiB, so that the
  // score GEMM, the softmax and the product with V find them in the core's L2 (2 MiB here) instead of
  // streaming a whole layer's scores (batch x heads x lq x lk floats: 50 MB at 64 frames, N = 157) through
  // memory several times. Results do not depend on it: no sum runs across frames.
  const uint64_t per_frame = uint64_t(s.lq) * s.lk * sizeof(float);
  const uint64_t fc = std::max<uint64_t>(1, chunk_bytes / std::max<uint64_t>(1, per_frame));
  return static_cast<uint32_t>(std::min<uint64_t>(fc, std::max(1u, s.batch)));
}

void MultiHeadAttention::forward(Backend& be, const AttentionShape& s, const Tensor& xq, const Tensor& xkv,
                                 const Tensor* keep, Tensor& y, Cache& c) const {
  const uint32_t H = heads, dh = d / H, nq = s.batch * s.lq, nk = s.batch * s.lk;
  c.Q = be.tensor(size_t(nq) * d);
  c.K = be.tensor(size_t(nk) * d);
  c.V = be.tensor(size_t(nk) * d);
  c.P = be.tensor(size_t(s.batch) * H * s.lq * s.lk);
  c.C = be.tensor(size_t(nq) * d);
  q.forward(be, nq, xq, c.Q);
  k.forward(be, nk, xkv, c.K);
  v.forward(be, nk, xkv, c.V);
  const uint64_t sq = uint64_t(s.lq) * d, sk = uint64_t(s.lk) * d, sp = uint64_t(s.lq) * s.lk;
  const uint32_t fc = frames_per_chunk(s);
  Tensor S = be.tensor(size_t(fc) * sp);  // one head's scores of one chunk of frames
  for (uint32_t b0 = 0; b0 < s.batch; b0 += fc) {
    const uint32_t nb = std::min(fc, s.batch - b0);
    Tensor keep_c = keep ? keep->slice(size_t(b0) * s.lk, size_t(nb) * s.lk) : Tensor();
    for (uint32_t h = 0; h < H; ++h) {
      const size_t oq = b0 * sq + size_t(h) * dh, ok = b0 * sk + size_t(h) * dh;
      Tensor Ph = c.P.slice((size_t(h) * s.batch + b0) * sp, size_t(nb) * sp);
      // S[b] = Q[b,:,h] K[b,:,h]^T
      be.gemm({.M = s.lq, .N = s.lk, .K = dh, .trans_b = true, .batch = nb, .lda = d, .ldb = d, .ldc = s.lk,
               .stride_a = sq, .stride_b = sk, .stride_c = sp},
              from(c.Q, oq), from(c.K, ok), S);
      be.softmax({nb * s.lq, s.lk, 1.0f / std::sqrt(float(dh)), s.lq}, S, keep ? &keep_c : nullptr, Ph);
      // C[b,:,h] = P[h,b] V[b,:,h]
      Tensor Ch = from(c.C, oq);
      be.gemm({.M = s.lq, .N = dh, .K = s.lk, .batch = nb, .lda = s.lk, .ldb = d, .ldc = d, .stride_a = sp,
               .stride_b = sk, .stride_c = sq},
              Ph, from(c.V, ok), Ch);
    }
  }
  o.forward(be, nq, c.C, y);
}

void MultiHeadAttention::backward(Backend& be, const AttentionShape& s, const Tensor& xq, const Tensor& xkv,
                                  const Tensor* keep, const Cache& c, const Tensor& dy, Tensor& dxq, Tensor& dxkv) {
  (void)keep;  // masked keys have P = 0, so their gradients vanish through softmax_backward
  const uint32_t H = heads, dh = d / H, nq = s.batch * s.lq, nk = s.batch * s.lk;
  const uint64_t sq = uint64_t(s.lq) * d, sk = uint64_t(s.lk) * d, sp = uint64_t(s.lq) * s.lk;
  const uint32_t fc = frames_per_chunk(s);
  Tensor dC = be.tensor(size_t(nq) * d), dP = be.tensor(size_t(fc) * sp), dS = be.tensor(size_t(fc) * sp);
  Tensor dQ = be.tensor(size_t(nq) * d), dK = be.tensor(size_t(nk) * d), dV = be.tensor(size_t(nk) * d);
  o.backward(be, nq, c.C, dy, &dC);
  for (uint32_t b0 = 0; b0 < s.batch; b0 += fc) {
    const uint32_t nb = std::min(fc, s.batch - b0);
    for (uint32_t h = 0; h < H; ++h) {
      const size_t oq = b0 * sq + size_t(h) * dh, ok = b0 * sk + size_t(h) * dh;
      const Tensor Ph = c.P.slice((size_t(h) * s.batch + b0) * sp, size_t(nb) * sp);
      Tensor dVh = from(dV, ok), dQh = from(dQ, oq), dKh = from(dK, ok);
      // dP[b] = dC[b,:,h] V[b,:,h]^T
      be.gemm({.M = s.lq, .N = s.lk, .K = dh, .trans_b = true, .batch = nb, .lda = d, .ldb = d, .ldc = s.lk,
               .stride_a = sq, .stride_b = sk, .stride_c = sp},
              from(dC, oq), from(c.V, ok), dP);
      // dV[b,:,h] = P[h,b]^T dC[b,:,h]
      be.gemm({.M = s.lk, .N = dh, .K = s.lq, .trans_a = true, .batch = nb, .lda = s.lk, .ldb = d, .ldc = d,
               .stride_a = sp, .stride_b = sq, .stride_c = sk},
              Ph, from(dC, oq), dVh);
      be.softmax_backward({nb * s.lq, s.lk, 1.0f / std::sqrt(float(dh))}, Ph, dP, dS);
      // dQ[b,:,h] = dS[b] K[b,:,h]
      be.gemm({.M = s.lq, .N = dh, .K = s.lk, .batch = nb, .lda = s.lk, .ldb = d, .ldc = d, .stride_a = sp,
               .stride_b = sk, .stride_c = sq},
              dS, from(c.K, ok), dQh);
      // dK[b,:,h] = dS[b]^T Q[b,:,h]
      be.gemm({.M = s.lk, .N = dh, .K = s.lq, .trans_a = true, .batch = nb, .lda = s.lk, .ldb = d, .ldc = d,
               .stride_a = sp, .stride_b = sq, .stride_c = sk},
              dS, from(c.Q, oq), dKh);
    }
  }
  q.backward(be, nq, xq, dQ, &dxq);
  k.backward(be, nk, xkv, dK, &dxkv);
  v.backward(be, nk, xkv, dV, &dxkv, /*accumulate_dx=*/true);
}

}  // namespace ratbody::nn
