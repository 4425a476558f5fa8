#include "ratbody/nn/linear.hpp"

#include <cmath>

#include "ratbody/check.hpp"

namespace ratbody::nn {

Linear Linear::create(Backend& be, uint32_t in, uint32_t out, uint64_t seed) {
  Linear l;
  l.in = in;
  l.out = out;
  const float bound = 1.0f / std::sqrt(float(in));
  l.weight = be.tensor(random_vector(size_t(out) * in, seed, -bound, bound));
  l.bias = be.tensor(random_vector(out, seed + 1, -bound, bound));
  l.grad_weight = be.tensor(size_t(out) * in);
  l.grad_bias = be.tensor(out);
  be.fill(l.grad_weight, 0.0f);
  be.fill(l.grad_bias, 0.0f);
  return l;
}

void Linear::forward(Backend& be, uint32_t rows, const Tensor& x, Tensor& y) const {
  // y [rows, out] = x [rows, in] · W^T [in, out] + b
  be.gemm({.M = rows, .N = out, .K = in, .trans_b = true}, x, weight, y, &bias);
}

void Linear::backward(Backend& be, uint32_t rows, const Tensor& x, const Tensor& dy, Tensor* dx, bool accumulate_dx,
                      bool accumulate_params) {
  if (dx) be.gemm({.M = rows, .N = in, .K = out, .beta = accumulate_dx ? 1.0f : 0.0f}, dy, weight, *dx);
  // dW [out, in] = dy^T [out, rows] · x [rows, in]
  be.gemm({.M = out, .N = in, .K = rows, .trans_a = true, .beta = accumulate_params ? 1.0f : 0.0f}, dy, x, grad_weight);
  if (!accumulate_params) {
    be.reduce_sum(ReduceAxis::rows, rows, out, dy, grad_bias);
  } else {
    Tensor db = be.tensor(out);
    be.reduce_sum(ReduceAxis::rows, rows, out, dy, db);
    be.elementwise(EwOp::add, grad_bias, &db, grad_bias);
  }
}

}  // namespace ratbody::nn
