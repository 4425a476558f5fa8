#include "ratbody/nn/feedforward.hpp"

namespace ratbody::nn {

FeedForward FeedForward::create(Backend& be, uint32_t d, uint32_t hidden, uint64_t seed) {
  return {Linear::create(be, d, hidden, seed), Linear::create(be, hidden, d, seed + 1)};
}

void FeedForward::forward(Backend& be, uint32_t rows, const Tensor& x, Tensor& y, Cache& c) const {
  c.hidden_pre = be.tensor(size_t(rows) * fc1.out);
  c.hidden = be.tensor(size_t(rows) * fc1.out);
  fc1.forward(be, rows, x, c.hidden_pre);
  be.elementwise(EwOp::gelu, c.hidden_pre, nullptr, c.hidden);
  fc2.forward(be, rows, c.hidden, y);
}

void FeedForward::backward(Backend& be, uint32_t rows, const Tensor& x, const Cache& c, const Tensor& dy, Tensor& dx) {
  Tensor dh = be.tensor(size_t(rows) * fc1.out);
  fc2.backward(be, rows, c.hidden, dy, &dh);
  be.elementwise(EwOp::gelu_bwd, c.hidden_pre, &dh, dh);
  fc1.backward(be, rows, x, dh, &dx);
}

}  // namespace ratbody::nn
