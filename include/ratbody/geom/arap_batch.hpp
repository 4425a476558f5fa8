// ARAP on a backend, batched over frames: the local/global iteration of geom::Arap written once against
// ratbody::Backend, so it runs on `vk` (the GLSL kernels arap_local, arap_rhs, arap_subst and gemm) or on
// `ref` (their kernels_ref twins), in float. The caller picks the backend, never a kernel.
//
//   const geom::Arap arap(rest, constraints);          // the CHOLMOD reference (double): factorises A
//   auto be = ratbody::make_backend("vk");
//   geom::ArapBatch batch(*be, arap);                   // float factor, mesh data, Schur operator uploaded
//   std::vector<Eigen::MatrixXd> out = batch.solve(frames, 10);
//
// One iteration for B frames, all on the backend (vertex-major n × 3B matrices, column 3b + d = coordinate d
// of frame b):
//   R = arap_local(U);  b = arap_rhs(R) + c                 c = DᵀW t_soft − A v      (per frame, host, double)
//   y = L⁻¹ P b;  [d; q] = [Pᵀ L⁻ᵀ y; t_hard − C v − C d]   (two arap_subst walks; A = Pᵀ L Lᵀ P, float L)
//   U = d + G q + v                                          (one gemm: [G | V] · [q; E], G = A⁻¹Cᵀ S⁻¹)
// The solve is for the displacement d from the rest pose v, not for positions: with A's condition number
// (3.5e6 on the rat) a float solve of positions misses the reference by 1.7e-4 of the bounding-box diagonal
// (docs/geometry.md, "Precision of the global step"); displacements are small, and so is their float error.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "ratbody/geom/arap.hpp"

namespace ratbody {
class Backend;
}

namespace ratbody::geom {

class ArapBatch {
 public:
  // Builds a sparse Cholesky factor of arap.system_matrix() (AMD ordering, double, stored in float) and the
  // Schur operator of the hard constraints, and uploads them with the mesh data to `backend`. The backend
  // must outlive this object; `arap` need not.
  ArapBatch(Backend& backend, const Arap& arap);
  ~ArapBatch();
  ArapBatch(ArapBatch&&) noexcept;

  // As Arap::solve: `iterations` local/global iterations per frame from the rest pose or from init (one n×3
  // pose per frame). Frames run max_frames_per_pass() at a time. InputError on targets or poses of the wrong
  // size or not finite.
  std::vector<Eigen::MatrixXd> solve(const std::vector<ArapFrame>& frames, int iterations,
                                     const std::vector<Eigen::MatrixXd>& init = {});

  // Frames per pass: R (n × B × 6 floats) stays within ~100 MiB, under lavapipe's 128 MiB per binding.
  int max_frames_per_pass() const;
  // Off-diagonal entries of the float Cholesky factor (each is read twice per iteration and right-hand side).
  size_t factor_entries() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratbody::geom
