// Multi-head attention, written against Backend (runs on vk and ref).
//
// Queries x_q (batch frames x lq tokens x d), keys and values from x_kv (batch x lk x d), `heads` heads of
// width dh = d / heads, row-major with the head as a slice of the feature axis:
//   Q = x_q Wq^T + bq,  K = x_kv Wk^T + bk,  V = x_kv Wv^T + bv,
//   P[b,h] = softmax(Q[b,:,h] K[b,:,h]^T / sqrt(dh))   over the keys kept in frame b,
//   C[b,:,h] = P[b,h] V[b,:,h],  y = C Wo^T + bo.
// keep (batch x lk, 0/1) masks keys that are missing in a frame (a keypoint not observed); null keeps all.
#pragma once
#include <cstdint>

#include "ratbody/nn/linear.hpp"

namespace ratbody::nn {

struct AttentionShape {
  uint32_t batch = 0, lq = 0, lk = 0;
};

struct MultiHeadAttention {
  uint32_t d = 0, heads = 0;
  Linear q, k, v, o;

  // What forward keeps for backward. P is head-major: P[h][b] (lq x lk) at (h * batch + b) * lq * lk.
  struct Cache {
    Tensor Q, K, V, P, C;
  };

  // Scores, softmax and P·V (and their backward) run a few frames at a time, head by head: a chunk's scores
  // for one head take at most about chunk_bytes (at least one frame per chunk). No sum runs across frames,
  // so the chunking does not change any result (tests/test_nn_attention.cpp checks the bytes).
  static constexpr uint64_t kChunkBytes = 256 * 1024;
  uint64_t chunk_bytes = kChunkBytes;
  uint32_t frames_per_chunk(const AttentionShape& s) const;

  static MultiHeadAttention create(Backend& be, uint32_t d, uint32_t heads, uint64_t seed);

  void forward(Backend& be, const AttentionShape& s, const Tensor& xq, const Tensor& xkv, const Tensor* keep,
               Tensor& y, Cache& cache) const;
  // Writes dxq and dxkv (for self-attention pass the same input twice and add the two gradients);
  // parameter gradients are written into q, k, v, o.
  void backward(Backend& be, const AttentionShape& s, const Tensor& xq, const Tensor& xkv, const Tensor* keep,
                const Cache& cache, const Tensor& dy, Tensor& dxq, Tensor& dxkv);
};

}  // namespace ratbody::nn
