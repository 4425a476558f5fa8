// Pre-norm Transformer layers (the residual stream is never normalised; each block normalises its input):
//   encoder:  h = x + SelfAttn(LN1(x));            y = h + FFN(LN2(h))
//   decoder:  h1 = q + SelfAttn(LN1(q));  h2 = h1 + CrossAttn(LN2(h1), m);  y = h2 + FFN(LN3(h2))
// where m is the encoder output. Self-attention in the encoder and cross-attention in the decoder mask the
// keypoints that a frame is missing (keep: batch x K flags); the decoder's self-attention sees all queries.
#pragma once
#include <cstdint>

#include "ratbody/nn/attention.hpp"
#include "ratbody/nn/feedforward.hpp"
#include "ratbody/nn/layernorm.hpp"

namespace ratbody::nn {

struct EncoderLayer {
  LayerNorm ln1, ln2;
  MultiHeadAttention attn;
  FeedForward ffn;

  struct Cache {
    LayerNorm::Cache ln1, ln2;
    Tensor n1, h, n2;
    MultiHeadAttention::Cache attn;
    FeedForward::Cache ffn;
  };

  static EncoderLayer create(Backend& be, uint32_t d, uint32_t heads, uint32_t hidden, uint64_t seed);
  // x, y: batch x tokens x d.
  void forward(Backend& be, uint32_t batch, uint32_t tokens, const Tensor& x, const Tensor* keep, Tensor& y,
               Cache& cache) const;
  void backward(Backend& be, uint32_t batch, uint32_t tokens, const Tensor& x, const Tensor* keep, const Cache& cache,
                const Tensor& dy, Tensor& dx);
};

struct DecoderLayer {
  LayerNorm ln1, ln2, ln3;
  MultiHeadAttention self_attn, cross_attn;
  FeedForward ffn;

  struct Cache {
    LayerNorm::Cache ln1, ln2, ln3;
    Tensor n1, h1, n2, h2, n3;
    MultiHeadAttention::Cache self_attn, cross_attn;
    FeedForward::Cache ffn;
  };

  static DecoderLayer create(Backend& be, uint32_t d, uint32_t heads, uint32_t hidden, uint64_t seed);
  // q, y: batch x queries x d; memory: batch x keys x d (the encoder output).
  void forward(Backend& be, uint32_t batch, uint32_t queries, uint32_t keys, const Tensor& q, const Tensor& memory,
               const Tensor* keep, Tensor& y, Cache& cache) const;
  // dmemory is written (not added to).
  void backward(Backend& be, uint32_t batch, uint32_t queries, uint32_t keys, const Tensor& q, const Tensor& memory,
                const Tensor* keep, const Cache& cache, const Tensor& dy, Tensor& dq, Tensor& dmemory);
};

}  // namespace ratbody::nn
