#include "kernels_ref/arap_local.hpp"

#include <bit>
#include <cstddef>

#include "kernels_ref/polar3.hpp"

namespace ratbody::ref {

template <class T>
void arap_local(const ArapTopology<T>& topo, int B, const T* U, T* R) {
  arap_local(topo, B, U, R, ArapStrides{static_cast<std::size_t>(topo.n), 1});
}

template <class T>
void arap_local(const ArapTopology<T>& topo, int B, const T* U, T* R, ArapStrides st) {
  for (int b = 0; b < B; ++b) {
    // Vertex v of frame b: u + 3 v st.vertex.
    const T* u = U + 3 * b * st.frame;
    const std::size_t sv = 3 * st.vertex;
    for (int k = 0; k < topo.n; ++k) {
      T C[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      for (int a = topo.vf_offset[k]; a < topo.vf_offset[k + 1]; ++a) {
        const int f = topo.vf_face[a];
        for (int c = 0; c < 3; ++c) {
          const int i = topo.F[3 * f + (c + 1) % 3], j = topo.F[3 * f + (c + 2) % 3];
          const T w = topo.w[3 * f + c];
          const T* e = topo.rest_edge + 9 * f + 3 * c;
          const T* ui = u + i * sv;
          const T* uj = u + j * sv;
          const T d[3] = {ui[0] - uj[0], ui[1] - uj[1], ui[2] - uj[2]};
          for (int r = 0; r < 3; ++r)
            for (int s = 0; s < 3; ++s) C[3 * r + s] += w * d[r] * e[s];
        }
      }
      polar3(C, R + 9 * (b * st.frame + k * st.vertex));
    }
  }
}

void arap_local_ring(int n, int B, const uint32_t* offset, const float* local, const float* U, float* R,
                     ArapStrides st) {
  for (int b = 0; b < B; ++b)
    for (int k = 0; k < n; ++k) {
      const float* uk = U + 3 * (b * st.frame + k * st.vertex);
      float C[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      for (uint32_t e = offset[k]; e < offset[k + 1]; ++e) {
        const float* a = local + 4 * e;
        const float* uj = U + 3 * (b * st.frame + std::bit_cast<uint32_t>(a[3]) * st.vertex);
        const float d[3] = {uj[0] - uk[0], uj[1] - uk[1], uj[2] - uk[2]};
        for (int r = 0; r < 3; ++r)
          for (int s = 0; s < 3; ++s) C[3 * r + s] += d[r] * a[s];
      }
      float Rk[9];
      polar3(C, Rk);
      float* out = R + 6 * (b * st.frame + k * st.vertex);
      for (int q = 0; q < 6; ++q) out[q] = Rk[q];  // rows 0 and 1
    }
}

template void arap_local<float>(const ArapTopology<float>&, int, const float*, float*);
template void arap_local<double>(const ArapTopology<double>&, int, const double*, double*);
template void arap_local<float>(const ArapTopology<float>&, int, const float*, float*, ArapStrides);
template void arap_local<double>(const ArapTopology<double>&, int, const double*, double*, ArapStrides);

}  // namespace ratbody::ref
