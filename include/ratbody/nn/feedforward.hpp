// The position-wise feed-forward block: FFN(x) = W2 GELU(W1 x + b1) + b2, hidden width 4 d by default.
// GELU is the tanh form (ratbody::EwOp::gelu).
#pragma once
#include <cstdint>

#include "ratbody/nn/linear.hpp"

namespace ratbody::nn {

struct FeedForward {
  Linear fc1, fc2;

  struct Cache {
    Tensor hidden_pre, hidden;  // W1 x + b1, and its GELU
  };

  static FeedForward create(Backend& be, uint32_t d, uint32_t hidden, uint64_t seed);
  void forward(Backend& be, uint32_t rows, const Tensor& x, Tensor& y, Cache& cache) const;
  void backward(Backend& be, uint32_t rows, const Tensor& x, const Cache& cache, const Tensor& dy, Tensor& dx);
};

}  // namespace ratbody::nn
