// The mesh data of the ARAP kernels (kernels_ref/arap_local.hpp), built once per rest mesh: corner lists,
// edge weights w_fc = ½ cot(angle at corner c) / 3, rest edge vectors, and the vertex → face adjacency (CSR,
// faces ascending). Owns the arrays; view() is what the kernels take (and what a GPU upload would copy).
#pragma once
#include <cstdint>
#include <vector>

#include "kernels_ref/arap_local.hpp"

namespace ratbody::ref {

template <class T>
struct ArapTopologyData {
  int n = 0, m = 0;
  std::vector<int> F, vf_offset, vf_face;
  std::vector<T> w, rest_edge;
  ArapTopology<T> view() const { return {n, m, F.data(), w.data(), rest_edge.data(), vf_offset.data(), vf_face.data()}; }
};

// V: n×3 rest positions (row-major), F: m×3 corners (row-major), indices assumed valid. Cotangents are
// computed in double and rounded to T; a degenerate face gets weight 0.
template <class T>
ArapTopologyData<T> arap_topology(int n, int m, const double* V, const int* F);

// The ring form of the two kernels (kernels_ref/arap_local.hpp, arap_rhs.hpp: arap_local_ring, arap_rhs_ring):
// the spokes-and-rims sums of vertex k regrouped by the vertex j ∈ ring(k) = {k} ∪ neighbours whose position
// or rotation they read, with the weights and rest edges folded into one 3-vector per (k, j):
//   C_k = Σ_{f∋k} Σ_c w_fc (u_i − u_j) e_fcᵀ = Σ_{j∈ring(k)} (u_j − u_k) a_kjᵀ,
//         a_kj = Σ_{f∋k, j∈f} Σ_c w_fc ([j = i_c] − [j = j_c]) e_fc          (Σ_j a_kj = 0, so − u_k is free)
//   b_k = Σ_{f∋k} (R_f0 + R_f1 + R_f2) s_fk = Σ_{j∈ring(k)} R_j g_kj,
//         s_fk = Σ_{c: k ∈ edge c} ±w_fc e_fc,  g_kj = Σ_{f∋k, j∈f} s_fk
// (e_fc = v_i − v_j the rest edge opposite corner c, i_c, j_c its ends, + when k = i_c). Far fewer loads per
// vertex than the per-face sums (each neighbour's u or R is read once, not once per shared face); the result
// differs from them by rounding only. Packed 4 floats per entry, the layout of the Vulkan kernels:
// local[4e .. 4e+2] = a_kj, local[4e+3] = bits of j; rhs likewise with g_kj; entries of k are
// offset[k] .. offset[k+1], j ascending (k itself included).
template <class T>
struct ArapRingData {
  int n = 0;
  std::vector<uint32_t> offset;
  std::vector<T> local, rhs;
};

// Built in double from the rest mesh (V: n×3, F: m×3 row-major), rounded to T (instantiated for float, the
// kernels' precision: the vertex index rides in the 4th float by its bits).
template <class T>
ArapRingData<T> arap_ring(int n, int m, const double* V, const int* F);

}  // namespace ratbody::ref
