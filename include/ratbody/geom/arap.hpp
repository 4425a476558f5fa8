// As-rigid-as-possible deformation (Sorkine & Alexa 2007), the spokes-and-rims energy of libigl, batched over
// frames: one mesh and one constraint set, factorised once; B frames that differ only in their targets.
//
//   E(u) = min_R  Σ_f Σ_{c=0..2} (½ cot θ_fc / 3) Σ_{k∈f} ‖(u_i − u_j) − R_k (v_i − v_j)‖²      (ARAP)
//        + Σ_s w_s ‖u(p_s) − t_s‖²                                                        (soft constraints)
//   subject to u(q_h) = t_h                                                              (hard constraints)
// (i, j) is the edge of face f opposite corner c, θ_fc the angle at that corner; u(p) = Σ_a β_a u_{f_a} is the
// deformed position of the surface point p = (face, β).
//
// Iteration (local/global): R_k = polar(Σ w (u_i − u_j)(v_i − v_j)ᵀ) per vertex (kernels_ref/arap_local), then
// the u minimising E for those R: with K = −L + DᵀWD (D the soft points' barycentric rows, W their weights) and
// C the hard points' rows, the KKT system  [K Cᵀ; C 0] [u; λ] = [b + DᵀW t_soft; t_hard]  (b from
// kernels_ref/arap_rhs) is solved exactly through  A = K + CᵀC  (SPD once the constraints fix translation):
//   y = A⁻¹ rhs,   μ = S⁻¹ (t_hard − C y),   u = y + W_h μ,   with  W_h = A⁻¹ Cᵀ,  S = C A⁻¹ Cᵀ  (h×h)
// A's sparse Cholesky factor (CHOLMOD), W_h and S's dense Cholesky are computed once, in the constructor. The
// frames' right-hand sides form one n × 3B' matrix (B' = 8 frames at a time, for the cache), so the global step
// is one many-right-hand-side solve and two small GEMMs. Each iteration cannot increase E (both steps minimise
// it exactly).
#pragma once
#include <Eigen/Sparse>
#include <memory>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

struct ArapConstraints {
  std::vector<SurfacePoint> hard;    // pinned exactly to their targets
  std::vector<SurfacePoint> soft;    // pulled towards their targets
  std::vector<double> soft_weights;  // one per soft point, >= 0 (a weight is per mm², relative to the cot weights)
};

// One frame's targets (mm): hard_targets h×3 and soft_targets s×3, in the order of ArapConstraints.
struct ArapFrame {
  Eigen::MatrixXd hard_targets;
  Eigen::MatrixXd soft_targets;
};

class Arap {
 public:
  // Factorises. InputError when the mesh or the constraints are invalid, or when the constraints do not fix
  // the translation of every connected component (A not positive definite), or hard constraints repeat.
  Arap(const Mesh& rest, const ArapConstraints& constraints);
  ~Arap();
  Arap(Arap&&) noexcept;
  Arap& operator=(Arap&&) noexcept;

  // `iterations` local/global iterations for each frame. init: empty (start from the rest pose) or one n×3
  // pose per frame (warm start, e.g. the previous frame's result). Returns the deformed n×3 vertices per frame.
  std::vector<Eigen::MatrixXd> solve(const std::vector<ArapFrame>& frames, int iterations,
                                     const std::vector<Eigen::MatrixXd>& init = {}) const;
  Eigen::MatrixXd solve(const ArapFrame& frame, int iterations, const Eigen::MatrixXd& init = {}) const;

  // E(u) above: ARAP energy with the optimal rotations plus the soft term (hard constraints not included).
  double energy(const Eigen::MatrixXd& U, const ArapFrame& frame) const;

  const Mesh& rest() const;
  const ArapConstraints& constraints() const;

  // The global step's matrices, for ports of the solve (a GPU backend factorises or inverts these itself):
  // A = −L + DᵀWD + CᵀC (n×n, SPD), C the hard points' barycentric rows (h×n), D the soft points' (s×n).
  const Eigen::SparseMatrix<double>& system_matrix() const;
  const Eigen::SparseMatrix<double>& hard_rows() const;
  const Eigen::SparseMatrix<double>& soft_rows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratbody::geom
