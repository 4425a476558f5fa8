#include "kernels_ref/arap_rhs.hpp"

#include <bit>
#include <cstddef>

namespace ratbody::ref {

template <class T>
void arap_rhs(const ArapTopology<T>& topo, int B, const T* R, T* rhs) {
  arap_rhs(topo, B, R, rhs, ArapStrides{static_cast<std::size_t>(topo.n), 1});
}

template <class T>
void arap_rhs(const ArapTopology<T>& topo, int B, const T* R, T* rhs, ArapStrides st) {
  for (int b = 0; b < B; ++b) {
    // Rotation of vertex v of frame b: rot + 9 v st.vertex.
    const T* rot = R + 9 * b * st.frame;
    const std::size_t sv = 9 * st.vertex;
    for (int k = 0; k < topo.n; ++k) {
      T acc[3] = {0, 0, 0};
      for (int a = topo.vf_offset[k]; a < topo.vf_offset[k + 1]; ++a) {
        const int f = topo.vf_face[a];
        T Rsum[9];
        for (int q = 0; q < 9; ++q)
          Rsum[q] = rot[sv * topo.F[3 * f] + q] + rot[sv * topo.F[3 * f + 1] + q] + rot[sv * topo.F[3 * f + 2] + q];
        for (int c = 0; c < 3; ++c) {
          const int i = topo.F[3 * f + (c + 1) % 3], j = topo.F[3 * f + (c + 2) % 3];
          if (i != k && j != k) continue;  // the edge opposite k's own corner
          const T sign = i == k ? T(1) : T(-1);
          const T w = sign * topo.w[3 * f + c];
          const T* e = topo.rest_edge + 9 * f + 3 * c;
          for (int r = 0; r < 3; ++r) acc[r] += w * (Rsum[3 * r] * e[0] + Rsum[3 * r + 1] * e[1] + Rsum[3 * r + 2] * e[2]);
        }
      }
      T* out = rhs + 3 * (b * st.frame + k * st.vertex);
      out[0] = acc[0];
      out[1] = acc[1];
      out[2] = acc[2];
    }
  }
}

void arap_rhs_ring(int n, int B, const uint32_t* offset, const float* ring, const float* R, float* rhs,
                   ArapStrides st) {
  for (int b = 0; b < B; ++b)
    for (int k = 0; k < n; ++k) {
      float acc[3] = {0, 0, 0};
      for (uint32_t e = offset[k]; e < offset[k + 1]; ++e) {
        const float* g = ring + 4 * e;
        const float* Rj = R + 6 * (b * st.frame + std::bit_cast<uint32_t>(g[3]) * st.vertex);
        const float r2[3] = {Rj[1] * Rj[5] - Rj[2] * Rj[4], Rj[2] * Rj[3] - Rj[0] * Rj[5], Rj[0] * Rj[4] - Rj[1] * Rj[3]};
        acc[0] += Rj[0] * g[0] + Rj[1] * g[1] + Rj[2] * g[2];
        acc[1] += Rj[3] * g[0] + Rj[4] * g[1] + Rj[5] * g[2];
        acc[2] += r2[0] * g[0] + r2[1] * g[1] + r2[2] * g[2];
      }
      float* out = rhs + 3 * (b * st.frame + k * st.vertex);
      out[0] = acc[0];
      out[1] = acc[1];
      out[2] = acc[2];
    }
}

template void arap_rhs<float>(const ArapTopology<float>&, int, const float*, float*);
template void arap_rhs<double>(const ArapTopology<double>&, int, const double*, double*);
template void arap_rhs<float>(const ArapTopology<float>&, int, const float*, float*, ArapStrides);
template void arap_rhs<double>(const ArapTopology<double>&, int, const double*, double*, ArapStrides);

}  // namespace ratbody::ref
