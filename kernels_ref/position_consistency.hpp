// CPU reference of shaders/position_consistency.comp and shaders/position_consistency_gather.comp: L_p, the
// position-consistency loss of RatBodyFormer (appendix B; the model's side is src/model/position_consistency),
// per point and its gradient, for many frames (formulas: ratbody::PositionConsistencyOp).
//
// The gradient of a point's term reaches four points (itself and its three neighbours). Rather than scatter,
// the terms kernel writes the four contributions of each term and the gather kernel sums, for every point,
// the contributions that reach it, in the order of its `users` list (point j, role q: 4 j + q) — the same sums
// in the same order on every backend, without atomics.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace ratbody::ref {

// The tables of n points: neighbours (a, b, c) per point (3n), coefficients (w_a, w_b, w_c, η) per point (4n,
// the kernels' vec4), and the inverse adjacency: users of point i are users[user_offset[i] .. user_offset[i+1]),
// ascending (4 j + q: role q = 0 for the term of i itself, 1..3 for i as neighbour a, b, c of j).
struct PositionConsistencyTables {
  uint32_t n = 0;
  std::vector<uint32_t> neighbours, user_offset, users;
  std::vector<float> coef;
};
// Throws std::invalid_argument when a neighbour is out of range or is the point itself.
PositionConsistencyTables position_consistency_tables(uint32_t n, const std::vector<std::array<int, 3>>& neighbours,
                                                      const std::vector<double>& weights /* 3n */,
                                                      const std::vector<double>& eta /* n */);

// Per frame b and point j: r = x_j − Σ_k w_k x_k − η m, m = n / √‖n‖, n = (x_b − x_a) × (x_c − x_a) (m = 0 when
// n = 0); dist[b n + j] = ‖r‖; with g = scale · r / ‖r‖ (0 when r = 0), e1 = x_b − x_a, e2 = x_c − x_a,
// g_n = ‖n‖^(−1/2) (I − ½ n̂ n̂ᵀ)(−η g), g1 = e2 × g_n, g2 = g_n × e1, the contributions (4 per term, each a
// vec4 with 0 last) terms[(b n + j) 4 + q]:  q = 0: g,  1 (to a): −w_a g − g1 − g2,  2 (b): −w_b g + g1,
// 3 (c): −w_c g + g2.
template <class T>
void position_consistency_terms(uint32_t frames, uint32_t n, const uint32_t* neighbours, const T* coef, const T* x,
                                T scale, T* dist, T* terms) {
  using V = std::array<T, 3>;
  auto sub = [](const V& p, const V& q) { return V{p[0] - q[0], p[1] - q[1], p[2] - q[2]}; };
  auto cross = [](const V& p, const V& q) {
    return V{p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
  };
  auto dot = [](const V& p, const V& q) { return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]; };
  for (uint32_t b = 0; b < frames; ++b)
    for (uint32_t j = 0; j < n; ++j) {
      const T* xf = x + size_t(b) * n * 3;
      auto at = [&](uint32_t i) { return V{xf[3 * i], xf[3 * i + 1], xf[3 * i + 2]}; };
      const V xj = at(j), xa = at(neighbours[3 * j]), xb = at(neighbours[3 * j + 1]), xc = at(neighbours[3 * j + 2]);
      const T wa = coef[4 * j], wb = coef[4 * j + 1], wc = coef[4 * j + 2], eta = coef[4 * j + 3];
      const V e1 = sub(xb, xa), e2 = sub(xc, xa), nv = cross(e1, e2);
      const T len = std::sqrt(dot(nv, nv));
      const T root = std::sqrt(len);
      V r;
      for (int d = 0; d < 3; ++d) {
        const T m = len > T(0) ? nv[d] / root : T(0);
        r[d] = xj[d] - wa * xa[d] - wb * xb[d] - wc * xc[d] - eta * m;
      }
      const T rn = std::sqrt(dot(r, r));
      dist[size_t(b) * n + j] = rn;
      V g{0, 0, 0}, g1{0, 0, 0}, g2{0, 0, 0};
      if (rn > T(0)) {
        for (int d = 0; d < 3; ++d) g[d] = scale * r[d] / rn;
        if (len > T(0)) {
          V gm, gn;
          for (int d = 0; d < 3; ++d) gm[d] = -eta * g[d];
          const T nd = dot(nv, gm) / (len * len);
          for (int d = 0; d < 3; ++d) gn[d] = (gm[d] - T(0.5) * nv[d] * nd) / root;
          g1 = cross(e2, gn);
          g2 = cross(gn, e1);
        }
      }
      T* t = terms + (size_t(b) * n + j) * 16;
      for (int d = 0; d < 3; ++d) {
        t[d] = g[d];
        t[4 + d] = -wa * g[d] - g1[d] - g2[d];
        t[8 + d] = -wb * g[d] + g1[d];
        t[12 + d] = -wc * g[d] + g2[d];
      }
      t[3] = t[7] = t[11] = t[15] = T(0);
    }
}

// grad[(b n + i) 3 + d] = Σ_{u ∈ users(i)} terms[(b n + u / 4) 4 + u % 4][d], in list order.
template <class T>
void position_consistency_gather(uint32_t frames, uint32_t n, const uint32_t* user_offset, const uint32_t* users,
                                 const T* terms, T* grad) {
  for (uint32_t b = 0; b < frames; ++b)
    for (uint32_t i = 0; i < n; ++i) {
      T s[3] = {0, 0, 0};
      for (uint32_t e = user_offset[i]; e < user_offset[i + 1]; ++e) {
        const T* t = terms + (size_t(b) * n * 4 + users[e]) * 4;
        for (int d = 0; d < 3; ++d) s[d] += t[d];
      }
      for (int d = 0; d < 3; ++d) grad[(size_t(b) * n + i) * 3 + d] = s[d];
    }
}

}  // namespace ratbody::ref
