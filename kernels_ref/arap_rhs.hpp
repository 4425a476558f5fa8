// The right-hand side of the ARAP global step (CPU reference), batched over B frames.
//
// With R fixed, ∂E/∂u = 0 for the energy in kernels_ref/arap_local.hpp gives  K u = b,  K = −L (cotmatrix),
//   b_i = Σ_{f∋i} Σ_{c: i ∈ edge c of f} ± w_fc (R_f0 + R_f1 + R_f2) (v_i' − v_j'),
// the sign + when i is the edge's first end i' = F[f][(c+1)%3], − when it is the second j' = F[f][(c+2)%3],
// R_f0..2 the rotations of the face's corners. A gather per vertex over its incident faces.
#pragma once
#include <cstdint>

#include "kernels_ref/arap_local.hpp"

namespace ratbody::ref {

// R: B×n×9 rotations; rhs: B×n×3 output.
template <class T>
void arap_rhs(const ArapTopology<T>& topo, int B, const T* R, T* rhs);
// The same with the records at the given strides (see ArapStrides in arap_local.hpp).
template <class T>
void arap_rhs(const ArapTopology<T>& topo, int B, const T* R, T* rhs, ArapStrides strides);

// The same right-hand side in the ring form (kernels_ref/arap_topology.hpp, ArapRingData), the Vulkan kernel's:
//   b_k = Σ_{e = offset[k] .. offset[k+1]−1} R_{j_e} g_e,   rhs: 4 floats per entry (g_e, then j_e by its bits);
// R with 6 floats per record, rows 0 and 1 (as arap_local_ring writes them); row 2 = row 0 × row 1.
void arap_rhs_ring(int n, int B, const uint32_t* offset, const float* rhs_ring, const float* R, float* rhs,
                   ArapStrides strides);

}  // namespace ratbody::ref
