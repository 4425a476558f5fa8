// CPU reference of shaders/point_l2.comp: per-point Euclidean distances and their gradient, the core of
// the masked L_3D loss (formulas: ratbody::PointL2Op).
#pragma once
#include <cmath>
#include <cstddef>
#include <span>

namespace ratbody::ref {

template <class T>
void point_l2(size_t n, T scale, std::span<const T> pred, std::span<const T> target, std::span<const T> mask,
              std::span<T> dist, std::span<T> grad) {
  for (size_t i = 0; i < n; ++i) {
    const double dx = double(pred[3 * i]) - target[3 * i], dy = double(pred[3 * i + 1]) - target[3 * i + 1],
                 dz = double(pred[3 * i + 2]) - target[3 * i + 2];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    const bool on = mask[i] != T(0);
    dist[i] = on ? T(d) : T(0);
    const double s = on && d > 0 ? double(scale) / d : 0.0;  // the gradient of |x| at 0 is taken as 0
    grad[3 * i] = T(s * dx);
    grad[3 * i + 1] = T(s * dy);
    grad[3 * i + 2] = T(s * dz);
  }
}

}  // namespace ratbody::ref
