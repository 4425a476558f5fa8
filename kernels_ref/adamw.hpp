// CPU reference of shaders/adamw.comp (formulas: ratbody::AdamWOp).
#pragma once
#include <cmath>
#include <span>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

inline void adamw(const AdamWOp& op, std::span<float> p, std::span<const float> g, std::span<float> m,
                  std::span<float> v) {
  const double bc1 = 1.0 - std::pow(double(op.beta1), op.step), bc2 = 1.0 - std::pow(double(op.beta2), op.step);
  for (size_t i = 0; i < p.size(); ++i) {
    const double mi = double(op.beta1) * m[i] + (1.0 - op.beta1) * g[i];
    const double vi = double(op.beta2) * v[i] + (1.0 - op.beta2) * double(g[i]) * g[i];
    m[i] = float(mi);
    v[i] = float(vi);
    p[i] = float(p[i] * (1.0 - double(op.lr) * op.weight_decay) -
                 op.lr * (mi / bc1) / (std::sqrt(vi / bc2) + op.eps));
  }
}

}  // namespace ratbody::ref
