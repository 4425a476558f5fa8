#include "ratbody/nn/transformer.hpp"

namespace ratbody::nn {

EncoderLayer EncoderLayer::create(Backend& be, uint32_t d, uint32_t heads, uint32_t hidden, uint64_t seed) {
  return {LayerNorm::create(be, d), LayerNorm::create(be, d), MultiHeadAttention::create(be, d, heads, seed),
          FeedForward::create(be, d, hidden, seed + 100)};
}

void EncoderLayer::forward(Backend& be, uint32_t batch, uint32_t tokens, const Tensor& x, const Tensor* keep, Tensor& y,
                           Cache& c) const {
  const uint32_t rows = batch * tokens, d = ln1.d;
  const size_t n = size_t(rows) * d;
  c.n1 = be.tensor(n);
  c.h = be.tensor(n);
  c.n2 = be.tensor(n);
  Tensor a = be.tensor(n), f = be.tensor(n);
  ln1.forward(be, rows, x, c.n1, c.ln1);
  attn.forward(be, {batch, tokens, tokens}, c.n1, c.n1, keep, a, c.attn);
  be.elementwise(EwOp::add, x, &a, c.h);
  ln2.forward(be, rows, c.h, c.n2, c.ln2);
  ffn.forward(be, rows, c.n2, f, c.ffn);
  be.elementwise(EwOp::add, c.h, &f, y);
}

void EncoderLayer::backward(Backend& be, uint32_t batch, uint32_t tokens, const Tensor& x, const Tensor* keep,
                            const Cache& c, const Tensor& dy, Tensor& dx) {
  const uint32_t rows = batch * tokens, d = ln1.d;
  const size_t n = size_t(rows) * d;
  Tensor dn2 = be.tensor(n), dh = be.tensor(n), dn1q = be.tensor(n), dn1kv = be.tensor(n), tmp = be.tensor(n);
  ffn.backward(be, rows, c.n2, c.ffn, dy, dn2);
  ln2.backward(be, rows, c.h, c.ln2, dn2, tmp);
  be.elementwise(EwOp::add, dy, &tmp, dh);  // the residual passes dy through
  attn.backward(be, {batch, tokens, tokens}, c.n1, c.n1, keep, c.attn, dh, dn1q, dn1kv);
  be.elementwise(EwOp::add, dn1q, &dn1kv, dn1q);  // queries and keys/values are the same tensor
  ln1.backward(be, rows, x, c.ln1, dn1q, tmp);
  be.elementwise(EwOp::add, dh, &tmp, dx);
}

DecoderLayer DecoderLayer::create(Backend& be, uint32_t d, uint32_t heads, uint32_t hidden, uint64_t seed) {
  return {LayerNorm::create(be, d),
          LayerNorm::create(be, d),
          LayerNorm::create(be, d),
          MultiHeadAttention::create(be, d, heads, seed),
          MultiHeadAttention::create(be, d, heads, seed + 50),
          FeedForward::create(be, d, hidden, seed + 100)};
}

void DecoderLayer::forward(Backend& be, uint32_t batch, uint32_t queries, uint32_t keys, const Tensor& q,
                           const Tensor& memory, const Tensor* keep, Tensor& y, Cache& c) const {
  const uint32_t rows = batch * queries, d = ln1.d;
  const size_t n = size_t(rows) * d;
  for (Tensor* t : {&c.n1, &c.h1, &c.n2, &c.h2, &c.n3}) *t = be.tensor(n);
  Tensor a = be.tensor(n);
  ln1.forward(be, rows, q, c.n1, c.ln1);
  self_attn.forward(be, {batch, queries, queries}, c.n1, c.n1, nullptr, a, c.self_attn);
  be.elementwise(EwOp::add, q, &a, c.h1);
  ln2.forward(be, rows, c.h1, c.n2, c.ln2);
  cross_attn.forward(be, {batch, queries, keys}, c.n2, memory, keep, a, c.cross_attn);
  be.elementwise(EwOp::add, c.h1, &a, c.h2);
  ln3.forward(be, rows, c.h2, c.n3, c.ln3);
  ffn.forward(be, rows, c.n3, a, c.ffn);
  be.elementwise(EwOp::add, c.h2, &a, y);
}

void DecoderLayer::backward(Backend& be, uint32_t batch, uint32_t queries, uint32_t keys, const Tensor& q,
                            const Tensor& memory, const Tensor* keep, const Cache& c, const Tensor& dy, Tensor& dq,
                            Tensor& dmemory) {
  const uint32_t rows = batch * queries, d = ln1.d;
  const size_t n = size_t(rows) * d;
  Tensor dn = be.tensor(n), dn_kv = be.tensor(n), tmp = be.tensor(n), dh2 = be.tensor(n), dh1 = be.tensor(n);
  ffn.backward(be, rows, c.n3, c.ffn, dy, dn);
  ln3.backward(be, rows, c.h2, c.ln3, dn, tmp);
  be.elementwise(EwOp::add, dy, &tmp, dh2);
  cross_attn.backward(be, {batch, queries, keys}, c.n2, memory, keep, c.cross_attn, dh2, dn, dmemory);
  ln2.backward(be, rows, c.h1, c.ln2, dn, tmp);
  be.elementwise(EwOp::add, dh2, &tmp, dh1);
  self_attn.backward(be, {batch, queries, queries}, c.n1, c.n1, nullptr, c.self_attn, dh1, dn, dn_kv);
  be.elementwise(EwOp::add, dn, &dn_kv, dn);
  ln1.backward(be, rows, q, c.ln1, dn, tmp);
  be.elementwise(EwOp::add, dh1, &tmp, dq);
}

}  // namespace ratbody::nn
