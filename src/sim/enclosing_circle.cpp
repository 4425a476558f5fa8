#include "sim/enclosing_circle.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace ratbody::sim {

namespace {
bool inside(const Circle& c, const Eigen::Vector2d& p) { return (p - c.centre).norm() <= c.radius * (1 + 1e-12) + 1e-9; }

Circle from2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return {(a + b) / 2, (a - b).norm() / 2}; }

Circle from3(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  Eigen::Vector2d ab = b - a, ac = c - a;
  double d = 2 * (ab.x() * ac.y() - ab.y() * ac.x());
  if (std::abs(d) < 1e-12) {  // collinear: the widest pair
    Circle best = from2(a, b);
    for (const Circle& k : {from2(a, c), from2(b, c)})
      if (k.radius > best.radius) best = k;
    return best;
  }
  Eigen::Vector2d u((ac.y() * ab.squaredNorm() - ab.y() * ac.squaredNorm()) / d,
                    (ab.x() * ac.squaredNorm() - ac.x() * ab.squaredNorm()) / d);
  return {a + u, u.norm()};
}
}  // namespace

Circle enclosing_circle(std::vector<Eigen::Vector2d> p) {
  if (p.empty()) return {};
  std::mt19937_64 rng(12345);
  std::shuffle(p.begin(), p.end(), rng);
  Circle c{p[0], 0};
  for (size_t i = 1; i < p.size(); ++i) {
    if (inside(c, p[i])) continue;
    c = {p[i], 0};
    for (size_t j = 0; j < i; ++j) {
      if (inside(c, p[j])) continue;
      c = from2(p[i], p[j]);
      for (size_t k = 0; k < j; ++k)
        if (!inside(c, p[k])) c = from3(p[i], p[j], p[k]);
    }
  }
  return c;
}

}  // namespace ratbody::sim
