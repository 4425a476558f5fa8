#include "ratbody/nn/attention.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ratbody::nn {
namespace {

// The slice of a [.., d] tensor that starts at head h's first feature (gemm reads it with ld = d).
Tensor head(const Tensor& t, uint32_t h, uint32_t width) { return t.slice(size_t(h) * width, t.size() - size_t(h) * width); }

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
  const uint64_t sq = uint64_t(s.lq) * d, sk = uint64_t(s.lk) * d, sp = uint64_t(H) * s.lq * s.lk;
  Tensor S = be.tensor(c.P.size());
  for (uint32_t h = 0; h < H; ++h) {  // S[b,h] = Q[b,:,h] K[b,:,h]^T
    Tensor Sh = head(S, h, s.lq * s.lk);
    be.gemm({.M = s.lq, .N = s.lk, .K = dh, .trans_b = true, .batch = s.batch, .lda = d, .ldb = d, .ldc = s.lk,
             .stride_a = sq, .stride_b = sk, .stride_c = sp},
            head(c.Q, h, dh), head(c.K, h, dh), Sh);
  }
  be.softmax({s.batch * H * s.lq, s.lk, 1.0f / std::sqrt(float(dh)), H * s.lq}, S, keep, c.P);
  for (uint32_t h = 0; h < H; ++h) {  // C[b,:,h] = P[b,h] V[b,:,h]
    Tensor Ch = head(c.C, h, dh);
    be.gemm({.M = s.lq, .N = dh, .K = s.lk, .batch = s.batch, .lda = s.lk, .ldb = d, .ldc = d, .stride_a = sp,
             .stride_b = sk, .stride_c = sq},
            head(c.P, h, s.lq * s.lk), head(c.V, h, dh), Ch);
  }
  o.forward(be, nq, c.C, y);
}

void MultiHeadAttention::backward(Backend& be, const AttentionShape& s, const Tensor& xq, const Tensor& xkv,
                                  const Tensor* keep, const Cache& c, const Tensor& dy, Tensor& dxq, Tensor& dxkv) {
  (void)keep;  // masked keys have P = 0, so their gradients vanish through softmax_backward
  const uint32_t H = heads, dh = d / H, nq = s.batch * s.lq, nk = s.batch * s.lk;
  const uint64_t sq = uint64_t(s.lq) * d, sk = uint64_t(s.lk) * d, sp = uint64_t(H) * s.lq * s.lk;
  Tensor dC = be.tensor(size_t(nq) * d), dP = be.tensor(c.P.size()), dS = be.tensor(c.P.size());
  Tensor dQ = be.tensor(size_t(nq) * d), dK = be.tensor(size_t(nk) * d), dV = be.tensor(size_t(nk) * d);
  o.backward(be, nq, c.C, dy, &dC);
  for (uint32_t h = 0; h < H; ++h) {
    Tensor dPh = head(dP, h, s.lq * s.lk), dVh = head(dV, h, dh);
    // dP[b,h] = dC[b,:,h] V[b,:,h]^T
    be.gemm({.M = s.lq, .N = s.lk, .K = dh, .trans_b = true, .batch = s.batch, .lda = d, .ldb = d, .ldc = s.lk,
             .stride_a = sq, .stride_b = sk, .stride_c = sp},
            head(dC, h, dh), head(c.V, h, dh), dPh);
    // dV[b,:,h] = P[b,h]^T dC[b,:,h]
    be.gemm({.M = s.lk, .N = dh, .K = s.lq, .trans_a = true, .batch = s.batch, .lda = s.lk, .ldb = d, .ldc = d,
             .stride_a = sp, .stride_b = sq, .stride_c = sk},
            head(c.P, h, s.lq * s.lk), head(dC, h, dh), dVh);
  }
  be.softmax_backward({s.batch * H * s.lq, s.lk, 1.0f / std::sqrt(float(dh))}, c.P, dP, dS);
  for (uint32_t h = 0; h < H; ++h) {
    Tensor dQh = head(dQ, h, dh), dKh = head(dK, h, dh);
    // dQ[b,:,h] = dS[b,h] K[b,:,h]
    be.gemm({.M = s.lq, .N = dh, .K = s.lk, .batch = s.batch, .lda = s.lk, .ldb = d, .ldc = d, .stride_a = sp,
             .stride_b = sk, .stride_c = sq},
            head(dS, h, s.lq * s.lk), head(c.K, h, dh), dQh);
    // dK[b,:,h] = dS[b,h]^T Q[b,:,h]
    be.gemm({.M = s.lk, .N = dh, .K = s.lq, .trans_a = true, .batch = s.batch, .lda = s.lk, .ldb = d, .ldc = d,
             .stride_a = sp, .stride_b = sq, .stride_c = sk},
            head(dS, h, s.lq * s.lk), head(c.Q, h, dh), dKh);
  }
  q.backward(be, nq, xq, dQ, &dxq);
  k.backward(be, nk, xkv, dK, &dxkv);
  v.backward(be, nk, xkv, dV, &dxkv, /*accumulate_dx=*/true);
}

}  // namespace ratbody::nn
