// The mesh data of the ARAP kernels (kernels_ref/arap_local.hpp), built once per rest mesh: corner lists,
// edge weights w_fc = ½ cot(angle at corner c) / 3, rest edge vectors, and the vertex → face adjacency (CSR,
// faces ascending). Owns the arrays; view() is what the kernels take (and what a GPU upload would copy).
#pragma once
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

}  // namespace ratbody::ref
