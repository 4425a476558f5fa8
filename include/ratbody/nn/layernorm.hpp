// Layer normalisation over the feature axis with learned gain and bias (formulas: ratbody::LayerNormOp).
#pragma once
#include <cstdint>

#include "ratbody/backend.hpp"

namespace ratbody::nn {

struct LayerNorm {
  uint32_t d = 0;
  float eps = 1e-5f;
  Tensor gamma, beta, grad_gamma, grad_beta;

  struct Cache {
    Tensor mean, rstd;
  };

  static LayerNorm create(Backend& be, uint32_t d);  // gamma = 1, beta = 0 (PyTorch's initialisation)
  void forward(Backend& be, uint32_t rows, const Tensor& x, Tensor& y, Cache& cache) const;
  void backward(Backend& be, uint32_t rows, const Tensor& x, const Cache& cache, const Tensor& dy, Tensor& dx);
};

}  // namespace ratbody::nn
