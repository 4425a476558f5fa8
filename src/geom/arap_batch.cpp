// ARAP batched over frames on a backend (include/ratbody/geom/arap_batch.hpp): the host part builds, once,
// the float Cholesky factor as two substitution walks, the Schur operator G and the mesh data; per call it
// builds the frames' constant terms in double; every iteration is five backend operations and a gemm.
#include "ratbody/geom/arap_batch.hpp"

#include <Eigen/Dense>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>

#include "ratbody/backend.hpp"
#include "ratbody/error.hpp"

namespace ratbody::geom {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

// Rows of an arap_subst walk (kernels_ref/arap_subst.hpp), appended one at a time.
struct Walk {
  std::vector<uint32_t> rows, entries;
  void entry(double value, int col) {
    entries.push_back(std::bit_cast<uint32_t>(static_cast<float>(value)));
    entries.push_back(static_cast<uint32_t>(col));
  }
  void end_row(int in, int out, double inv_diag) {
    rows.push_back(static_cast<uint32_t>(entries.size() / 2));
    rows.push_back(static_cast<uint32_t>(in));
    rows.push_back(static_cast<uint32_t>(out));
    rows.push_back(std::bit_cast<uint32_t>(static_cast<float>(inv_diag)));
  }
  uint32_t count() const { return static_cast<uint32_t>(rows.size() / 4); }
};

}  // namespace

struct ArapBatch::Impl {
  Backend& be;
  int n = 0, h = 0, s = 0, kp = 0;  // kp: columns of [G | V | 0], a multiple of 4 (gemm's vec4 path)
  Mesh rest;
  SpMat C, D;
  Eigen::VectorXd soft_w;
  Eigen::MatrixXd Av;  // A v (n×3), v the rest pose: the displacement form's right-hand-side shift
  Eigen::MatrixXd Cv;  // C v (h×3)
  ArapRingTensors ring;
  Tensor fwd_blocks, fwd_entries, bwd_blocks, bwd_entries, G;
  uint32_t fwd_count = 0, bwd_count = 0;  // blocks of each walk
  size_t factor_nnz = 0;

  explicit Impl(Backend& b) : be(b) {}
};

ArapBatch::ArapBatch(Backend& backend, const Arap& arap) : impl_(std::make_unique<Impl>(backend)) {
  Impl& I = *impl_;
  I.rest = arap.rest();
  I.n = I.rest.num_vertices();
  I.C = arap.hard_rows();
  I.D = arap.soft_rows();
  I.h = static_cast<int>(I.C.rows());
  I.s = static_cast<int>(I.D.rows());
  I.soft_w = Eigen::Map<const Eigen::VectorXd>(arap.constraints().soft_weights.data(), I.s);
  const SpMat& A = arap.system_matrix();
  I.Av = A * I.rest.V;
  I.Cv = I.C * I.rest.V;

  // Mesh data of the local step and the right-hand side: the ring form (kernels_ref/arap_topology.hpp).
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = I.rest.V;
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = I.rest.F;
  I.ring = backend.arap_ring_tensors(I.n, I.rest.num_faces(), Vr.data(), Fr.data());

  // P A Pᵀ = L Lᵀ in double (AMD ordering), stored in float. Pivot r is vertex perm[r].
  Eigen::SimplicialLLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> llt(A);
  if (llt.info() != Eigen::Success) throw InputError("ArapBatch: the system matrix is not positive definite");
  const SpMat L = llt.matrixL();                                    // column-major: column r = rows below r
  const Eigen::SparseMatrix<double, Eigen::RowMajor> Lrow = L;      // row r = columns left of r
  const Eigen::VectorXi perm = llt.permutationPinv().indices();
  // Forward, L y = P b: row r reads b at vertex perm[r], writes y[r].
  Walk fwd;
  for (int r = 0; r < I.n; ++r) {
    double diag = 0;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(Lrow, r); it; ++it)
      if (it.col() < r) fwd.entry(it.value(), it.col()); else diag = it.value();
    fwd.end_row(perm[r], r, 1.0 / diag);
  }
  // Backward, Lᵀ z = y, d = Pᵀ z: rows n−1 down to 0, d kept in vertex order (columns mapped through perm);
  // then the hard constraints' residuals q = (t_hard − C v) − C d, rows n .. n+h−1 of the same walk.
  Walk bwd;
  for (int r = I.n - 1; r >= 0; --r) {
    double diag = 0;
    for (SpMat::InnerIterator it(L, r); it; ++it)
      if (it.row() > r) bwd.entry(it.value(), perm[it.row()]); else diag = it.value();
    bwd.end_row(r, perm[r], 1.0 / diag);
  }
  const Eigen::SparseMatrix<double, Eigen::RowMajor> Crow = I.C;
  for (int q = 0; q < I.h; ++q) {
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(Crow, q); it; ++it) bwd.entry(it.value(), it.col());
    bwd.end_row(I.n + q, I.n + q, 1.0);
  }
  I.factor_nnz = fwd.entries.size() / 2;
  // The kernels run the walks in blocks of rows (kernels_ref/arap_subst.hpp).
  const ArapSubstTensors fb = backend.arap_subst_tensors(fwd.count(), fwd.rows.data(), fwd.entries.data(), uint32_t(I.n));
  const ArapSubstTensors bb = backend.arap_subst_tensors(bwd.count(), bwd.rows.data(), bwd.entries.data(), uint32_t(I.n + I.h));
  I.fwd_count = fb.blocks;
  I.bwd_count = bb.blocks;
  I.fwd_blocks = fb.block_words;
  I.fwd_entries = fb.entry_words;
  I.bwd_blocks = bb.block_words;
  I.bwd_entries = bb.entry_words;

  // [G | V | 0] (n × kp), G = W_h S⁻¹ with W_h = A⁻¹ Cᵀ, S = C W_h: the hard constraints' correction.
  I.kp = (I.h + 3 + 3) / 4 * 4;
  Eigen::MatrixXd Gext = Eigen::MatrixXd::Zero(I.n, I.kp);
  if (I.h > 0) {
    const Eigen::MatrixXd Wh = llt.solve(Eigen::MatrixXd(I.C.transpose()));
    const Eigen::MatrixXd S = I.C * Wh;
    Gext.leftCols(I.h) = Wh * Eigen::MatrixXd(0.5 * (S + S.transpose())).llt().solve(Eigen::MatrixXd::Identity(I.h, I.h));
  }
  Gext.middleCols(I.h, 3) = I.rest.V;
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Gf = Gext.cast<float>();
  I.G = backend.tensor(std::span<const float>(Gf.data(), Gf.size()));
}

ArapBatch::~ArapBatch() = default;
ArapBatch::ArapBatch(ArapBatch&&) noexcept = default;

int ArapBatch::max_frames_per_pass() const {
  const double per_frame = 24.0 * impl_->n;  // bytes of R per frame (two rows of each rotation)
  const int b = static_cast<int>(100.0 * 1024 * 1024 / per_frame);
  if (b >= 1024) return 1024;
  if (b >= 64) return b / 64 * 64;
  return std::max(4, b / 4 * 4);
}

size_t ArapBatch::factor_entries() const { return impl_->factor_nnz; }

std::vector<Eigen::MatrixXd> ArapBatch::solve(const std::vector<ArapFrame>& frames, int iterations,
                                              const std::vector<Eigen::MatrixXd>& init) {
  Impl& I = *impl_;
  Backend& be = I.be;
  const int n = I.n, h = I.h, s = I.s, B = static_cast<int>(frames.size());
  if (iterations < 0) throw InputError("ArapBatch: iterations must be >= 0");
  if (!init.empty() && static_cast<int>(init.size()) != B)
    throw InputError("ArapBatch: " + std::to_string(init.size()) + " initial poses for " + std::to_string(B) + " frames");
  for (int f = 0; f < B; ++f) {
    if (frames[f].hard_targets.rows() != h || (h > 0 && frames[f].hard_targets.cols() != 3) ||
        frames[f].soft_targets.rows() != s || (s > 0 && frames[f].soft_targets.cols() != 3))
      throw InputError("ArapBatch frame " + std::to_string(f) + ": expected " + std::to_string(h) + "×3 hard and " +
                       std::to_string(s) + "×3 soft targets");
    if (!frames[f].hard_targets.allFinite() || !frames[f].soft_targets.allFinite())
      throw InputError("ArapBatch frame " + std::to_string(f) + ": targets must be finite");
    if (!init.empty() && (init[f].rows() != n || init[f].cols() != 3 || !init[f].allFinite()))
      throw InputError("ArapBatch frame " + std::to_string(f) + ": initial pose must be a finite " + std::to_string(n) + "×3");
  }
  std::vector<Eigen::MatrixXd> out(B);
  if (B == 0) return out;
  const int chunk = std::min(B, max_frames_per_pass());
  const size_t kmax = 3 * static_cast<size_t>(chunk);
  // Work tensors for the largest pass, reused: x = [U; q; E; 0] ((n + kp) × 3B), y = [L⁻¹Pb; t_hard − C v].
  Tensor x = be.tensor((n + I.kp) * kmax), y = be.tensor((n + h) * kmax), rhs = be.tensor(n * kmax),
         c = be.tensor(n * kmax), R = be.tensor(2 * n * kmax);
  for (int f0 = 0; f0 < B; f0 += chunk) {
    const int Bc = std::min(chunk, B - f0);
    const uint32_t k = 3 * Bc;
    const size_t nk = size_t(n) * k;
    Tensor U = x.slice(0, nk), Xtail = x.slice(nk, size_t(I.kp) * k), Rc = R.slice(0, 2 * nk),
           rhs_c = rhs.slice(0, nk), c_c = c.slice(0, nk), y_c = y.slice(0, size_t(n + h) * k);
    // Host, double: the frames' constant terms, vertex-major (row i, column 3b + d).
    std::vector<float> host(nk);
    Eigen::MatrixXd soft(n, 3);
    for (int b = 0; b < Bc; ++b) {
      const ArapFrame& fr = frames[f0 + b];
      soft = -I.Av;
      if (s > 0) soft += I.D.transpose() * (I.soft_w.asDiagonal() * fr.soft_targets);
      for (int i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d) host[size_t(i) * k + 3 * b + d] = static_cast<float>(soft(i, d));
    }
    be.write(c_c, host);
    for (int b = 0; b < Bc; ++b) {
      const Eigen::MatrixXd& P = init.empty() ? I.rest.V : init[f0 + b];
      for (int i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d) host[size_t(i) * k + 3 * b + d] = static_cast<float>(P(i, d));
    }
    be.write(U, host);
    // Rows n.. of x: q (written by the backward walk), then E (row h + d: 1 in the columns of coordinate d).
    std::vector<float> tail(size_t(I.kp) * k, 0.0f);
    for (int d = 0; d < 3; ++d)
      for (int b = 0; b < Bc; ++b) tail[size_t(h + d) * k + 3 * b + d] = 1.0f;
    be.write(Xtail, tail);
    if (h > 0) {
      std::vector<float> th(size_t(h) * k);
      for (int b = 0; b < Bc; ++b) {
        const Eigen::MatrixXd t = frames[f0 + b].hard_targets - I.Cv;
        for (int q = 0; q < h; ++q)
          for (int d = 0; d < 3; ++d) th[size_t(q) * k + 3 * b + d] = static_cast<float>(t(q, d));
      }
      Tensor y_tail = y.slice(nk, size_t(h) * k);
      be.write(y_tail, th);
    }

    const ArapOp op{uint32_t(n), uint32_t(Bc)};
    for (int it = 0; it < iterations; ++it) {
      be.arap_local(op, I.ring, U, Rc);
      be.arap_rhs(op, I.ring, Rc, rhs_c);
      be.elementwise(EwOp::add, rhs_c, &c_c, rhs_c);
      be.arap_subst({I.fwd_count, k, uint32_t(n), uint32_t(n)}, I.fwd_blocks, I.fwd_entries, rhs_c, y_c);
      Tensor xq = x.slice(0, size_t(n + h) * k);
      be.arap_subst({I.bwd_count, k, uint32_t(n + h), uint32_t(n + h)}, I.bwd_blocks, I.bwd_entries, y_c, xq);
      // U = d + [G | V | 0] · [q; E; 0]
      be.gemm({.M = uint32_t(n), .N = k, .K = uint32_t(I.kp), .beta = 1.0f}, I.G, Xtail, U);
    }
    be.read(U, host);
    for (int b = 0; b < Bc; ++b) {
      Eigen::MatrixXd& P = out[f0 + b];
      P.resize(n, 3);
      for (int i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d) P(i, d) = host[size_t(i) * k + 3 * b + d];
    }
  }
  return out;
}

}  // namespace ratbody::geom
