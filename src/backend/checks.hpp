// Argument checks shared by the backends: the op's shape against the tensors' sizes.
#pragma once
#include <stdexcept>
#include <string>

#include "ratbody/backend.hpp"

namespace ratbody::detail {

inline void need(const Tensor& t, uint64_t n, const char* op, const char* what) {
  if (t.size() < n)
    throw std::invalid_argument(std::string(op) + ": " + what + " holds " + std::to_string(t.size()) +
                                " elements, needs " + std::to_string(n));
}

inline void check_gemm(const GemmOp& r, const Tensor& a, const Tensor& b, const Tensor& c, const Tensor* bias) {
  need(a, r.extent_a(), "gemm", "A");
  need(b, r.extent_b(), "gemm", "B");
  need(c, r.extent_c(), "gemm", "C");
  if (bias) need(*bias, r.N, "gemm", "bias");
}

inline void check_elementwise(EwOp op, const Tensor& a, const Tensor* b, const Tensor& y) {
  std::string name = "elementwise " + to_string(op);
  if (a.size() != y.size()) throw std::invalid_argument(name + ": a and y differ in size");
  if (is_binary(op) && (!b || b->size() != y.size()))
    throw std::invalid_argument(name + ": needs b of the same size as y");
}

inline void check_reduce(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, const Tensor& y) {
  need(x, uint64_t(rows) * cols, "reduce_sum", "x");
  need(y, axis == ReduceAxis::rows ? cols : rows, "reduce_sum", "y");
}

}  // namespace ratbody::detail
