// exp and tanh over arrays, for the references' transcendental-heavy loops (GELU, softmax). On x86-64
// with glibc these are glibc's vector functions (libmvec: at most 4 ulp, so float results rounded from the
// double ones match std::exp / std::tanh to the last bit nearly always); elsewhere the scalar functions.
// Same machine, same bytes.
#pragma once
#include <cstddef>

namespace ratbody::ref {

void exp_n(const double* x, double* y, size_t n);   // y[i] = exp(x[i]); y may be x
void exp_n(const float* x, float* y, size_t n);     // the same in float
void tanh_n(const double* x, double* y, size_t n);  // y[i] = tanh(x[i]); y may be x

}  // namespace ratbody::ref
