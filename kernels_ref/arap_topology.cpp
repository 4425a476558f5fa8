#include "kernels_ref/arap_topology.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <map>

namespace ratbody::ref {

template <class T>
ArapTopologyData<T> arap_topology(int n, int m, const double* V, const int* F) {
  ArapTopologyData<T> t;
  t.n = n;
  t.m = m;
  t.F.assign(F, F + 3 * m);
  t.w.resize(3 * m);
  t.rest_edge.resize(9 * m);
  std::vector<int> count(n, 0);
  for (int f = 0; f < m; ++f)
    for (int c = 0; c < 3; ++c) {
      const int k = F[3 * f + c], i = F[3 * f + (c + 1) % 3], j = F[3 * f + (c + 2) % 3];
      double a[3], b[3];
      for (int d = 0; d < 3; ++d) {
        a[d] = V[3 * i + d] - V[3 * k + d];
        b[d] = V[3 * j + d] - V[3 * k + d];
        t.rest_edge[9 * f + 3 * c + d] = static_cast<T>(V[3 * i + d] - V[3 * j + d]);
      }
      const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
      const double cross = std::sqrt(cx * cx + cy * cy + cz * cz), dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
      t.w[3 * f + c] = static_cast<T>(cross > 0.0 ? 0.5 * dot / cross / 3.0 : 0.0);
      ++count[k];
    }
  t.vf_offset.assign(n + 1, 0);
  for (int k = 0; k < n; ++k) t.vf_offset[k + 1] = t.vf_offset[k] + count[k];
  t.vf_face.resize(t.vf_offset[n]);
  std::vector<int> fill(t.vf_offset.begin(), t.vf_offset.end() - 1);
  for (int f = 0; f < m; ++f)
    for (int c = 0; c < 3; ++c) t.vf_face[fill[F[3 * f + c]]++] = f;
  return t;
}

template <class T>
ArapRingData<T> arap_ring(int n, int m, const double* V, const int* F) {
  const ArapTopologyData<double> t = arap_topology<double>(n, m, V, F);
  // Per vertex k, the (j → a_kj, g_kj) sums, j ascending.
  std::vector<std::map<int, std::array<double, 6>>> ring(n);
  for (int f = 0; f < m; ++f)
    for (int kc = 0; kc < 3; ++kc) {
      const int k = F[3 * f + kc];
      double s[3] = {0, 0, 0};  // s_fk
      for (int c = 0; c < 3; ++c) {
        const int i = F[3 * f + (c + 1) % 3], j = F[3 * f + (c + 2) % 3];
        const double w = t.w[3 * f + c];
        const double* e = &t.rest_edge[9 * f + 3 * c];
        auto& ai = ring[k][i];
        auto& aj = ring[k][j];
        for (int d = 0; d < 3; ++d) {
          ai[d] += w * e[d];
          aj[d] -= w * e[d];
        }
        if (i == k || j == k)
          for (int d = 0; d < 3; ++d) s[d] += (i == k ? w : -w) * e[d];
      }
      for (int a = 0; a < 3; ++a)
        for (int d = 0; d < 3; ++d) ring[k][F[3 * f + a]][3 + d] += s[d];
    }
  ArapRingData<T> r;
  r.n = n;
  r.offset.assign(1, 0);
  for (int k = 0; k < n; ++k) {
    for (const auto& [j, v] : ring[k]) {
      const float bits = std::bit_cast<float>(static_cast<uint32_t>(j));
      r.local.insert(r.local.end(), {T(v[0]), T(v[1]), T(v[2]), T(bits)});
      r.rhs.insert(r.rhs.end(), {T(v[3]), T(v[4]), T(v[5]), T(bits)});
    }
    r.offset.push_back(static_cast<uint32_t>(r.local.size() / 4));
  }
  return r;
}

template ArapTopologyData<float> arap_topology<float>(int, int, const double*, const int*);
template ArapRingData<float> arap_ring<float>(int, int, const double*, const int*);
template ArapTopologyData<double> arap_topology<double>(int, int, const double*, const int*);

}  // namespace ratbody::ref
