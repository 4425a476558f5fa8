#include "ratbody/nn/network.hpp"

#include <stdexcept>

namespace ratbody::nn {

Network::Network(Backend& be, const NetworkConfig& c) : config_(c) {
  if (c.d == 0 || c.heads == 0 || c.d % c.heads != 0) throw std::invalid_argument("network: d must be a multiple of heads");
  embed_p_ = Linear::create(be, c.token_features, c.d, c.seed);
  embed_b_ = Linear::create(be, c.token_features, c.d, c.seed + 1);
  head_ = Linear::create(be, c.d, 3, c.seed + 2);
  for (uint32_t i = 0; i < c.encoder_layers; ++i)
    encoder_.push_back(EncoderLayer::create(be, c.d, c.heads, c.hidden, c.seed + 1000 * (i + 1)));
  for (uint32_t i = 0; i < c.decoder_layers; ++i)
    decoder_.push_back(DecoderLayer::create(be, c.d, c.heads, c.hidden, c.seed + 1000 * (i + 1) + 500));
  ln_e_ = LayerNorm::create(be, c.d);
  ln_d_ = LayerNorm::create(be, c.d);
}

void Network::forward(Backend& be, const Shape& s, const Tensor& f_p, const Tensor& f_b, const Tensor* keep,
                      Tensor& delta, Cache& c) {
  const uint32_t d = config_.d, rk = s.batch * s.keypoints, rn = s.batch * s.points;
  c.e0 = be.tensor(size_t(rk) * d);
  c.q0 = be.tensor(size_t(rn) * d);
  embed_p_.forward(be, rk, f_p, c.e0);
  embed_b_.forward(be, rn, f_b, c.q0);
  c.enc_in.assign(encoder_.size(), Tensor());
  c.enc.assign(encoder_.size(), {});
  Tensor x = c.e0;
  for (size_t i = 0; i < encoder_.size(); ++i) {
    c.enc_in[i] = x;
    Tensor y = be.tensor(size_t(rk) * d);
    encoder_[i].forward(be, s.batch, s.keypoints, x, keep, y, c.enc[i]);
    x = y;
  }
  c.memory_pre = x;
  c.memory = be.tensor(size_t(rk) * d);
  ln_e_.forward(be, rk, c.memory_pre, c.memory, c.ln_e);
  c.dec_in.assign(decoder_.size(), Tensor());
  c.dec.assign(decoder_.size(), {});
  Tensor q = c.q0;
  for (size_t i = 0; i < decoder_.size(); ++i) {
    c.dec_in[i] = q;
    Tensor y = be.tensor(size_t(rn) * d);
    decoder_[i].forward(be, s.batch, s.points, s.keypoints, q, c.memory, keep, y, c.dec[i]);
    q = y;
  }
  c.y_pre = q;
  c.y = be.tensor(size_t(rn) * d);
  ln_d_.forward(be, rn, c.y_pre, c.y, c.ln_d);
  head_.forward(be, rn, c.y, delta);
}

void Network::backward(Backend& be, const Shape& s, const Tensor& f_p, const Tensor& f_b, const Tensor* keep,
                       const Cache& c, const Tensor& ddelta, Tensor* df_p, Tensor* df_b) {
  const uint32_t d = config_.d, rk = s.batch * s.keypoints, rn = s.batch * s.points;
  Tensor dy = be.tensor(size_t(rn) * d), dq = be.tensor(size_t(rn) * d);
  head_.backward(be, rn, c.y, ddelta, &dy);
  ln_d_.backward(be, rn, c.y_pre, c.ln_d, dy, dq);
  // Every decoder layer reads the same memory: its gradients add up.
  Tensor dmem = be.tensor(size_t(rk) * d), dmem_i = be.tensor(size_t(rk) * d);
  be.fill(dmem, 0.0f);
  for (size_t i = decoder_.size(); i-- > 0;) {
    Tensor dq_in = be.tensor(size_t(rn) * d);
    decoder_[i].backward(be, s.batch, s.points, s.keypoints, c.dec_in[i], c.memory, keep, c.dec[i], dq, dq_in, dmem_i);
    be.elementwise(EwOp::add, dmem, &dmem_i, dmem);
    dq = dq_in;
  }
  embed_b_.backward(be, rn, f_b, dq, df_b);
  Tensor dx = be.tensor(size_t(rk) * d);
  ln_e_.backward(be, rk, c.memory_pre, c.ln_e, dmem, dx);
  for (size_t i = encoder_.size(); i-- > 0;) {
    Tensor dx_in = be.tensor(size_t(rk) * d);
    encoder_[i].backward(be, s.batch, s.keypoints, c.enc_in[i], keep, c.enc[i], dx, dx_in);
    dx = dx_in;
  }
  embed_p_.backward(be, rk, f_p, dx, df_p);
}

namespace {
void add_linear(std::vector<Parameter>& ps, const std::string& name, Linear& l) {
  ps.push_back({name + ".weight", &l.weight, &l.grad_weight});
  ps.push_back({name + ".bias", &l.bias, &l.grad_bias});
}
void add_ln(std::vector<Parameter>& ps, const std::string& name, LayerNorm& l) {
  ps.push_back({name + ".weight", &l.gamma, &l.grad_gamma});
  ps.push_back({name + ".bias", &l.beta, &l.grad_beta});
}
void add_attention(std::vector<Parameter>& ps, const std::string& name, MultiHeadAttention& a) {
  add_linear(ps, name + ".q", a.q);
  add_linear(ps, name + ".k", a.k);
  add_linear(ps, name + ".v", a.v);
  add_linear(ps, name + ".o", a.o);
}
void add_ffn(std::vector<Parameter>& ps, const std::string& name, FeedForward& f) {
  add_linear(ps, name + ".fc1", f.fc1);
  add_linear(ps, name + ".fc2", f.fc2);
}
}  // namespace

std::vector<Parameter> Network::parameters() {
  std::vector<Parameter> ps;
  add_linear(ps, "embed_p", embed_p_);
  add_linear(ps, "embed_b", embed_b_);
  for (size_t i = 0; i < encoder_.size(); ++i) {
    const std::string n = "encoder." + std::to_string(i);
    add_ln(ps, n + ".ln1", encoder_[i].ln1);
    add_attention(ps, n + ".attn", encoder_[i].attn);
    add_ln(ps, n + ".ln2", encoder_[i].ln2);
    add_ffn(ps, n + ".ffn", encoder_[i].ffn);
  }
  add_ln(ps, "encoder.norm", ln_e_);
  for (size_t i = 0; i < decoder_.size(); ++i) {
    const std::string n = "decoder." + std::to_string(i);
    add_ln(ps, n + ".ln1", decoder_[i].ln1);
    add_attention(ps, n + ".self_attn", decoder_[i].self_attn);
    add_ln(ps, n + ".ln2", decoder_[i].ln2);
    add_attention(ps, n + ".cross_attn", decoder_[i].cross_attn);
    add_ln(ps, n + ".ln3", decoder_[i].ln3);
    add_ffn(ps, n + ".ffn", decoder_[i].ffn);
  }
  add_ln(ps, "decoder.norm", ln_d_);
  add_linear(ps, "head", head_);
  return ps;
}

}  // namespace ratbody::nn
