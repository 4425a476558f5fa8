// The ARAP kernels' CPU references: the per-vertex local step and the per-vertex right-hand side of the
// global step, batched over B frames that share one mesh. Flat arrays only, one output per vertex and frame,
// each a gather over the vertex's incident faces in a fixed order (no scatter, no atomics: a shader port is one
// invocation per (vertex, frame) with the same loops).
//
// Energy (spokes and rims, libigl's ARAP_ENERGY_TYPE_SPOKES_AND_RIMS), rest positions v, deformed u:
//   E(u, R) = Σ_f Σ_{c=0..2} w_fc Σ_{k∈f} ‖(u_i − u_j) − R_k (v_i − v_j)‖²,
//   (i, j) = (F[f][(c+1)%3], F[f][(c+2)%3]) is the edge opposite corner c, w_fc = ½ cot(angle at corner c) / 3.
// So each face's three edges enter the rotation of each of its three corners.
#pragma once
#include <cstddef>
#include <cstdint>

namespace ratbody::ref {

// Where the record of (frame b, vertex k) lives in U, R and rhs: at b·frame + k·vertex records (a record is
// 3 floats of U and rhs, 9 of R). Frame-major B×n (the default): {n, 1}; vertex-major n×B, the layout of the
// Vulkan port (row k holds every frame's values, the n × 3B right-hand-side matrix of the global step): {1, B}.
struct ArapStrides {
  std::size_t frame = 0, vertex = 1;
};

// The mesh data both kernels read (built once per mesh by arap_topology.hpp; the layout a GPU buffer takes).
template <class T>
struct ArapTopology {
  int n = 0, m = 0;                  // vertices, faces
  const int* F = nullptr;            // m×3 corners
  const T* w = nullptr;              // m×3: w[3f + c] = ½ cot(corner c) / 3, the weight of the edge opposite c
  const T* rest_edge = nullptr;      // m×3×3: rest_edge[9f + 3c + d] = (v_i − v_j)_d for that edge
  const int* vf_offset = nullptr;    // n+1: faces around vertex k are vf_face[vf_offset[k] .. vf_offset[k+1])
  const int* vf_face = nullptr;      // ascending face ids
};

// Local step. For every frame b and vertex k:
//   C_k = Σ_{f∋k} Σ_c w_fc (u_i − u_j)(v_i − v_j)ᵀ,   R_k = polar3(C_k) = argmax_{R∈SO(3)} tr(Rᵀ C_k),
// which minimises E over R_k with u fixed (also where w_fc < 0).
// U: B×n×3 deformed positions; R: B×n×9 (row-major 3×3) output.
template <class T>
void arap_local(const ArapTopology<T>& topo, int B, const T* U, T* R);
// The same with the records at the given strides.
template <class T>
void arap_local(const ArapTopology<T>& topo, int B, const T* U, T* R, ArapStrides strides);

// The same local step in the ring form (kernels_ref/arap_topology.hpp, ArapRingData), the Vulkan kernel's:
//   C_k = Σ_{e = offset[k] .. offset[k+1]−1} (u_{j_e} − u_k) a_eᵀ,   R_k = polar3(C_k),
// local: 4 floats per entry (a_e, then j_e by its bits). R here has 6 floats per record: the first two rows of
// R_k (R[6 q + 3 r + c], r < 2); the third is their cross product, so the right-hand side, which reads a
// rotation once per ring entry, loads half of what a full matrix would cost.
void arap_local_ring(int n, int B, const uint32_t* offset, const float* local, const float* U, float* R,
                     ArapStrides strides);

}  // namespace ratbody::ref
