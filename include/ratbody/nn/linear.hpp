// A fully connected layer, y = x W^T + b, written against Backend (runs on vk and ref).
// x is rows x in, W is out x in (PyTorch's layout), b has out entries.
//   backward: dx = dy W,  dW = dy^T x,  db = sum over rows of dy.
#pragma once
#include <cstdint>

#include "ratbody/backend.hpp"

namespace ratbody::nn {

struct Linear {
  uint32_t in = 0, out = 0;
  Tensor weight, bias;            // parameters
  Tensor grad_weight, grad_bias;  // written (or added to) by backward

  // PyTorch's default initialisation: W and b uniform in [-1/sqrt(in), 1/sqrt(in)], from `seed`.
  static Linear create(Backend& be, uint32_t in, uint32_t out, uint64_t seed);

  void forward(Backend& be, uint32_t rows, const Tensor& x, Tensor& y) const;
  // dx may be null. accumulate_dx adds to dx; accumulate_params adds to the parameter gradients.
  void backward(Backend& be, uint32_t rows, const Tensor& x, const Tensor& dy, Tensor* dx, bool accumulate_dx = false,
                bool accumulate_params = false);
};

}  // namespace ratbody::nn
