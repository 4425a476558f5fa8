// The two per-vertex steps of ARAP in double precision, the library's own (geom::Arap's): the local step (each
// vertex's best rotation) and the right-hand side of the global step. Energy: spokes and rims (libigl's
// ARAP_ENERGY_TYPE_SPOKES_AND_RIMS), rest positions v, deformed u,
//   E(u, R) = Σ_f Σ_{c=0..2} w_fc Σ_{k∈f} ‖(u_i − u_j) − R_k (v_i − v_j)‖²,   w_fc = ½ cot(angle at c) / 3,
// (i, j) the edge of face f opposite its corner c. The shaders' references (kernels_ref/arap_local, arap_rhs) compute
// the same two steps their own way (their own polar decomposition, flat arrays); tests hold this file against them,
// so the references stay an oracle and are not the library.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom::detail {

class ArapSteps {
 public:
  explicit ArapSteps(const Mesh& rest);

  int num_vertices() const { return n_; }

  // Local step: R[k] = argmax_{R ∈ SO(3)} tr(Rᵀ C_k), C_k = Σ_{f∋k} Σ_c w_fc (u_i − u_j)(v_i − v_j)ᵀ, for the n×3
  // pose U. R points at n rotations.
  void rotations(const Eigen::Ref<const Eigen::MatrixXd>& U, Eigen::Matrix3d* R) const;

  // Right-hand side of the global step (K u = b, K = −L) for the n rotations R: b is n×3,
  //   b_k = Σ_{f∋k} Σ_{c: k ∈ edge c} ±w_fc (R_f0 + R_f1 + R_f2)(v_i − v_j),  + when k = i, − when k = j.
  void rhs(const Eigen::Matrix3d* R, Eigen::Ref<Eigen::MatrixXd> b) const;

  // E(U, R) above (without constraint terms).
  double energy(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Matrix3d* R) const;

 private:
  struct Edge {
    int i = 0, j = 0;      // the edge's ends, F(f, c+1) and F(f, c+2)
    double w = 0.0;        // ½ cot(angle at corner c) / 3 (0 on a degenerate face)
    Eigen::Vector3d rest;  // v_i − v_j
  };
  // The two sums regrouped by the vertices of k's one-ring (k included), which costs a third of the sums over
  // faces and edges:  C_k = Σ_j (u_j − u_k) a_kjᵀ  and  b_k = Σ_j R_j g_kj, with
  //   a_kj = Σ_{f∋k} Σ_c w_fc (v_i − v_j)([j = i] − [j = j'])   (the edge (i, j') opposite corner c; Σ_j a_kj = 0),
  //   g_kj = Σ_{f∋k, j∈f} s_fk,  s_fk = Σ_{c: k ∈ edge c} ±w_fc (v_i − v_j').
  struct RingEntry {
    int j = 0;
    Eigen::Vector3d a = Eigen::Vector3d::Zero(), g = Eigen::Vector3d::Zero();
  };
  int n_ = 0;
  Eigen::MatrixXi F_;
  std::vector<Edge> edges_;                 // edges_[3 f + c]: the edge of face f opposite corner c
  std::vector<int> ring_offset_;            // vertex k's entries: ring_[ring_offset_[k] .. ring_offset_[k+1]), j ascending
  std::vector<RingEntry> ring_;
};

}  // namespace ratbody::geom::detail
