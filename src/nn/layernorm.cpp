#include "ratbody/nn/layernorm.hpp"

#include <vector>

namespace ratbody::nn {

LayerNorm LayerNorm::create(Backend& be, uint32_t d) {
  LayerNorm l;
  l.d = d;
  l.gamma = be.tensor(std::vector<float>(d, 1.0f));
  l.beta = be.tensor(std::vector<float>(d, 0.0f));
  l.grad_gamma = be.tensor(d);
  l.grad_beta = be.tensor(d);
  be.fill(l.grad_gamma, 0.0f);
  be.fill(l.grad_beta, 0.0f);
  return l;
}

void LayerNorm::forward(Backend& be, uint32_t rows, const Tensor& x, Tensor& y, Cache& c) const {
  c.mean = be.tensor(rows);
  c.rstd = be.tensor(rows);
  be.layernorm({rows, d, eps}, x, gamma, beta, y, c.mean, c.rstd);
}

void LayerNorm::backward(Backend& be, uint32_t rows, const Tensor& x, const Cache& c, const Tensor& dy, Tensor& dx) {
  be.layernorm_backward({rows, d, eps}, x, gamma, c.mean, c.rstd, dy, dx, grad_gamma, grad_beta);
}

}  // namespace ratbody::nn
