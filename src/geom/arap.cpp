// ARAP precomputation (the CHOLMOD factor, the Schur complement of the hard constraints) and the batched
// local/global iteration. The local step and the right-hand side are geom's own (geom/arap_steps.hpp).
#include "ratbody/geom/arap.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "geom/arap_steps.hpp"
#include "ratbody/error.hpp"
#include "ratbody/geom/cotmatrix.hpp"

namespace ratbody::geom {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

// Rows of the barycentric evaluation operator: (P u)_r = Σ_a β_a u_{F(face_r, a)}.
SpMat barycentric_rows(const Mesh& mesh, const std::vector<SurfacePoint>& points) {
  std::vector<Eigen::Triplet<double>> t;
  for (size_t r = 0; r < points.size(); ++r)
    for (int a = 0; a < 3; ++a) t.emplace_back(static_cast<int>(r), mesh.F(points[r].face, a), points[r].bary(a));
  SpMat P(static_cast<Eigen::Index>(points.size()), mesh.num_vertices());
  P.setFromTriplets(t.begin(), t.end());
  return P;
}

// Every connected component (faces sharing vertices) needs a hard constraint or a soft one of weight > 0,
// or A = K + DᵀWD + CᵀC is singular (the component could translate freely).
void check_components_fixed(const Mesh& mesh, const ArapConstraints& cons) {
  std::vector<int> parent(mesh.num_vertices());
  for (int i = 0; i < mesh.num_vertices(); ++i) parent[i] = i;
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int c = 1; c < 3; ++c) parent[find(mesh.F(f, c))] = find(mesh.F(f, 0));
  std::vector<char> fixed(mesh.num_vertices(), 0);
  for (const auto& p : cons.hard) fixed[find(mesh.F(p.face, 0))] = 1;
  for (size_t s = 0; s < cons.soft.size(); ++s)
    if (cons.soft_weights[s] > 0) fixed[find(mesh.F(cons.soft[s].face, 0))] = 1;
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (!fixed[find(mesh.F(f, 0))])
      throw InputError("ARAP: the connected component containing face " + std::to_string(f) +
                       " has no hard constraint and no soft constraint of weight > 0 (it could move freely)");
}

void check_every_vertex_in_a_face(const Mesh& mesh) {
  std::vector<char> used(mesh.num_vertices(), 0);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) used[mesh.F(f, c)] = 1;
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (!used[v]) throw InputError("ARAP mesh: vertex " + std::to_string(v) + " is in no face (remove unreferenced vertices)");
}

void check_points(const Mesh& mesh, const std::vector<SurfacePoint>& points, const char* kind) {
  for (size_t r = 0; r < points.size(); ++r) {
    const auto& p = points[r];
    const std::string what = std::string("ARAP ") + kind + " constraint " + std::to_string(r);
    if (p.face < 0 || p.face >= mesh.num_faces()) throw InputError(what + ": face " + std::to_string(p.face) + " out of range");
    if (!p.bary.allFinite() || std::abs(p.bary.sum() - 1.0) > 1e-6 || (p.bary.array() < -1e-9).any())
      throw InputError(what + ": barycentric coordinates must be >= 0 and sum to 1");
  }
}

}  // namespace

struct Arap::Impl {
  Mesh rest;
  ArapConstraints constraints;
  std::unique_ptr<detail::ArapSteps> steps;  // the local step and the global step's right-hand side
  // Global step.
  SpMat C, D;                      // hard rows (h×n), soft rows (s×n)
  SpMat A;                         // −L + DᵀWD + CᵀC
  Eigen::VectorXd soft_w;          // s
  Eigen::CholmodDecomposition<SpMat, Eigen::Lower> A_factor;  // A = K + DᵀWD + CᵀC
  Eigen::MatrixXd W_h;             // A⁻¹ Cᵀ (n×h)
  Eigen::LLT<Eigen::MatrixXd> S_factor;  // S = C A⁻¹ Cᵀ

  // u for all frames at once: R (B×n rotations, frame-major) → n×3B, column 3b+d is coordinate d of frame b.
  Eigen::MatrixXd global_step(int B, const std::vector<Eigen::Matrix3d>& R, const ArapFrame* frames) const {
    const int n = rest.num_vertices();
    Eigen::MatrixXd rhs(n, 3 * B);
    for (int f = 0; f < B; ++f) steps->rhs(R.data() + static_cast<size_t>(f) * n, rhs.middleCols(3 * f, 3));
    if (D.rows() > 0) {
      Eigen::MatrixXd Ts(D.rows(), 3 * B);
      for (int f = 0; f < B; ++f) Ts.middleCols(3 * f, 3) = soft_w.asDiagonal() * frames[f].soft_targets;
      rhs += D.transpose() * Ts;
    }
    Eigen::MatrixXd Y = A_factor.solve(rhs);
    if (C.rows() > 0) {
      Eigen::MatrixXd Th(C.rows(), 3 * B);
      for (int f = 0; f < B; ++f) Th.middleCols(3 * f, 3) = frames[f].hard_targets;
      const Eigen::MatrixXd mu = S_factor.solve(Th - C * Y);
      Y += W_h * mu;
    }
    return Y;
  }
};

Arap::Arap(const Mesh& rest, const ArapConstraints& constraints) : impl_(std::make_unique<Impl>()) {
  validate_mesh(rest, "ARAP mesh");
  check_every_vertex_in_a_face(rest);
  check_points(rest, constraints.hard, "hard");
  check_points(rest, constraints.soft, "soft");
  if (constraints.soft_weights.size() != constraints.soft.size())
    throw InputError("ARAP: " + std::to_string(constraints.soft.size()) + " soft constraints but " +
                     std::to_string(constraints.soft_weights.size()) + " weights");
  for (size_t s = 0; s < constraints.soft_weights.size(); ++s)
    if (!(constraints.soft_weights[s] >= 0.0) || !std::isfinite(constraints.soft_weights[s]))
      throw InputError("ARAP soft constraint " + std::to_string(s) + ": weight must be finite and >= 0");
  check_components_fixed(rest, constraints);
  Impl& I = *impl_;
  I.rest = rest;
  I.constraints = constraints;

  I.steps = std::make_unique<detail::ArapSteps>(rest);

  // A = −L + DᵀWD + CᵀC, factorised once.
  I.C = barycentric_rows(rest, constraints.hard);
  I.D = barycentric_rows(rest, constraints.soft);
  I.soft_w = Eigen::Map<const Eigen::VectorXd>(constraints.soft_weights.data(), static_cast<Eigen::Index>(constraints.soft_weights.size()));
  SpMat A = -cotmatrix(rest);
  if (I.D.rows() > 0) A += SpMat(I.D.transpose() * I.soft_w.asDiagonal() * I.D);
  if (I.C.rows() > 0) A += SpMat(I.C.transpose() * I.C);
  I.A_factor.setMode(Eigen::CholmodSupernodalLLt);
  I.A_factor.compute(A);
  I.A = A;
  if (I.A_factor.info() != Eigen::Success)
    throw InputError("ARAP: the constraints do not fix every connected component (need a hard constraint, or a soft "
                     "one with weight > 0, on each)");
  if (I.C.rows() > 0) {
    I.W_h = I.A_factor.solve(Eigen::MatrixXd(I.C.transpose()));
    const Eigen::MatrixXd S = I.C * I.W_h;
    I.S_factor.compute(0.5 * (S + S.transpose()));
    // Independent rows give S's eigenvalues in (0, 1]; a near-zero pivot means repeated/dependent constraints.
    const Eigen::MatrixXd Lf = I.S_factor.matrixL();
    if (I.S_factor.info() != Eigen::Success || Lf.diagonal().minCoeff() < 1e-7)
      throw InputError("ARAP: the hard constraints are linearly dependent (two at the same surface point?)");
  }
}

Arap::~Arap() = default;
Arap::Arap(Arap&&) noexcept = default;
Arap& Arap::operator=(Arap&&) noexcept = default;
const Mesh& Arap::rest() const { return impl_->rest; }
const ArapConstraints& Arap::constraints() const { return impl_->constraints; }
const Eigen::SparseMatrix<double>& Arap::system_matrix() const { return impl_->A; }
const Eigen::SparseMatrix<double>& Arap::hard_rows() const { return impl_->C; }
const Eigen::SparseMatrix<double>& Arap::soft_rows() const { return impl_->D; }

std::vector<Eigen::MatrixXd> Arap::solve(const std::vector<ArapFrame>& frames, int iterations,
                                         const std::vector<Eigen::MatrixXd>& init) const {
  const Impl& I = *impl_;
  const int n = I.rest.num_vertices(), B = static_cast<int>(frames.size());
  const Eigen::Index h = I.C.rows(), s = I.D.rows();
  if (iterations < 0) throw InputError("ARAP: iterations must be >= 0");
  if (!init.empty() && static_cast<int>(init.size()) != B)
    throw InputError("ARAP: " + std::to_string(init.size()) + " initial poses for " + std::to_string(B) + " frames");
  for (int f = 0; f < B; ++f) {
    if (frames[f].hard_targets.rows() != h || (h > 0 && frames[f].hard_targets.cols() != 3) ||
        frames[f].soft_targets.rows() != s || (s > 0 && frames[f].soft_targets.cols() != 3))
      throw InputError("ARAP frame " + std::to_string(f) + ": expected " + std::to_string(h) + "×3 hard and " +
                       std::to_string(s) + "×3 soft targets");
    if (!frames[f].hard_targets.allFinite() || !frames[f].soft_targets.allFinite())
      throw InputError("ARAP frame " + std::to_string(f) + ": targets must be finite");
    if (!init.empty() && (init[f].rows() != n || init[f].cols() != 3))
      throw InputError("ARAP frame " + std::to_string(f) + ": initial pose must be " + std::to_string(n) + "×3");
  }
  // Frames are independent: they go through all iterations in chunks of kArapChunk, which keeps a chunk's
  // U, R and right-hand sides in cache (on the rat without chunks, B = 1024 took 11.1 ms per iteration and
  // frame against 7.6 ms at B = 1, on a loaded 2-core machine) while each global step stays a solve with
  // 3·kArapChunk right-hand sides.
  constexpr int kArapChunk = 8;
  std::vector<Eigen::MatrixXd> out(B, Eigen::MatrixXd(n, 3));
  for (int f0 = 0; f0 < B; f0 += kArapChunk) {
    const int Bc = std::min(kArapChunk, B - f0);
    // The chunk's poses side by side, n×3Bc (the global step's layout): frame f is columns 3f..3f+2.
    Eigen::MatrixXd Y(n, 3 * Bc);
    for (int f = 0; f < Bc; ++f) Y.middleCols(3 * f, 3) = init.empty() ? I.rest.V : init[f0 + f];
    std::vector<Eigen::Matrix3d> R(static_cast<size_t>(Bc) * n);
    for (int it = 0; it < iterations; ++it) {
      for (int f = 0; f < Bc; ++f) I.steps->rotations(Y.middleCols(3 * f, 3), R.data() + static_cast<size_t>(f) * n);
      Y = I.global_step(Bc, R, frames.data() + f0);
    }
    for (int f = 0; f < Bc; ++f) out[f0 + f] = Y.middleCols(3 * f, 3);
  }
  return out;
}

Eigen::MatrixXd Arap::solve(const ArapFrame& frame, int iterations, const Eigen::MatrixXd& init) const {
  std::vector<Eigen::MatrixXd> inits;
  if (init.size() > 0) inits.push_back(init);
  return solve(std::vector<ArapFrame>{frame}, iterations, inits).front();
}

double Arap::energy(const Eigen::MatrixXd& U, const ArapFrame& frame) const {
  const Impl& I = *impl_;
  const int n = I.rest.num_vertices();
  if (U.rows() != n || U.cols() != 3) throw InputError("ARAP energy: the pose must be " + std::to_string(n) + "×3");
  if (I.D.rows() > 0 && (frame.soft_targets.rows() != I.D.rows() || frame.soft_targets.cols() != 3))
    throw InputError("ARAP energy: expected " + std::to_string(I.D.rows()) + "×3 soft targets");
  std::vector<Eigen::Matrix3d> R(n);
  I.steps->rotations(U, R.data());
  double E = I.steps->energy(U, R.data());
  if (I.D.rows() > 0) E += I.soft_w.dot((I.D * U - frame.soft_targets).rowwise().squaredNorm());
  return E;
}

}  // namespace ratbody::geom
