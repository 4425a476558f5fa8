// GaussianRat's binding: forward and backward of the construction in include/ratbody/splat/binding.hpp.
#include "ratbody/splat/binding.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/model/canonical.hpp"
#include "ratbody/model/ratbodyformer.hpp"
#include "splat/gaussian_math.hpp"

namespace ratbody::splat {
namespace {
using detail::quat_matrix;
using detail::quat_matrix_backward;
using detail::sigmoid;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

void check_rows(const std::string& field, Eigen::Index rows, Eigen::Index cols, Eigen::Index want_rows,
                Eigen::Index want_cols) {
  if (rows != want_rows || cols != want_cols)
    throw InputError("Gaussian binding: " + field + " is " + std::to_string(rows) + "x" + std::to_string(cols) +
                     ", expected " + std::to_string(want_rows) + "x" + std::to_string(want_cols));
}

template <class M>
void check_finite(const std::string& field, const M& m) {
  if (!m.allFinite()) throw InputError("Gaussian binding: " + field + " has a value that is not finite");
}

// The per-face quantities the forward pass needs and the backward pass reuses.
struct Face {
  Vec3 v[3], e1, e2, c, t, b, n;
  double L = 0, A2 = 0, k = 0;
  Mat3 frame;  // [t b n]
};

Face face_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int f) {
  Face r;
  for (int i = 0; i < 3; ++i) r.v[i] = V.row(F(f, i)).transpose();
  r.e1 = r.v[1] - r.v[0];
  r.e2 = r.v[2] - r.v[0];
  r.c = r.e1.cross(r.e2);
  r.A2 = r.c.norm();
  r.L = r.e1.norm();
  if (!(r.A2 > 0) || !(r.L > 0)) throw InputError("Gaussian binding: face " + std::to_string(f) + " has zero area");
  r.n = r.c / r.A2;
  r.t = r.e1 / r.L;
  r.b = r.n.cross(r.t);
  r.k = 0.5 * (r.L + r.A2 / r.L);
  r.frame.col(0) = r.t;
  r.frame.col(1) = r.b;
  r.frame.col(2) = r.n;
  return r;
}

Vec3 softmax3(const Vec3& x) {
  const double m = x.maxCoeff();
  Vec3 e = (x.array() - m).exp();
  return e / e.sum();
}

BoundGaussians zeros_like(const BoundGaussians& g) {
  BoundGaussians r;
  r.face = g.face;
  r.bary = Eigen::MatrixXd::Zero(g.bary.rows(), g.bary.cols());
  r.offset = Eigen::VectorXd::Zero(g.offset.size());
  r.pose_weights = Eigen::MatrixXd::Zero(g.pose_weights.rows(), g.pose_weights.cols());
  r.log_scale = Eigen::MatrixXd::Zero(g.log_scale.rows(), g.log_scale.cols());
  r.rotation = Eigen::MatrixXd::Zero(g.rotation.rows(), g.rotation.cols());
  r.opacity = Eigen::VectorXd::Zero(g.opacity.size());
  r.colour = Eigen::MatrixXd::Zero(g.colour.rows(), g.colour.cols());
  r.sh1 = Eigen::MatrixXd::Zero(g.sh1.rows(), g.sh1.cols());
  return r;
}

}  // namespace

void validate_binding(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                      const Eigen::VectorXd& pose) {
  const Eigen::Index n = g.face.size();
  if (V.cols() != 3) throw InputError("Gaussian binding: vertices have " + std::to_string(V.cols()) + " columns, expected 3");
  if (F.cols() != 3) throw InputError("Gaussian binding: faces have " + std::to_string(F.cols()) + " columns, expected 3");
  check_finite("vertices", V);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int i = 0; i < 3; ++i)
      if (F(f, i) < 0 || F(f, i) >= V.rows())
        throw InputError("Gaussian binding: face " + std::to_string(f) + " names vertex " + std::to_string(F(f, i)) +
                         ", the mesh has " + std::to_string(V.rows()));
  for (Eigen::Index i = 0; i < n; ++i)
    if (g.face[i] < 0 || g.face[i] >= F.rows())
      throw InputError("Gaussian binding: face id " + std::to_string(g.face[i]) + " of Gaussian " + std::to_string(i) +
                       " is out of range (the mesh has " + std::to_string(F.rows()) + " faces)");
  check_rows("bary", g.bary.rows(), g.bary.cols(), n, 3);
  check_rows("offset", g.offset.rows(), 1, n, 1);
  check_rows("pose_weights", g.pose_weights.rows(), g.pose_weights.cols(), n, pose.size());
  check_rows("log_scale", g.log_scale.rows(), g.log_scale.cols(), n, 3);
  check_rows("rotation", g.rotation.rows(), g.rotation.cols(), n, 4);
  check_rows("opacity", g.opacity.rows(), 1, n, 1);
  check_rows("colour", g.colour.rows(), g.colour.cols(), n, 3);
  if (g.sh1.size() > 0 || g.sh1.cols() > 0) check_rows("sh1", g.sh1.rows(), g.sh1.cols(), n, 9);
  check_finite("sh1", g.sh1);
  check_finite("bary", g.bary);
  check_finite("offset", g.offset);
  check_finite("pose_weights", g.pose_weights);
  check_finite("log_scale", g.log_scale);
  check_finite("rotation", g.rotation);
  check_finite("opacity", g.opacity);
  check_finite("colour", g.colour);
  check_finite("pose", pose);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(g.rotation.row(i).norm() > 1e-12))
      throw InputError("Gaussian binding: rotation of Gaussian " + std::to_string(i) + " is zero");
}

FaceFrames face_frames(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  FaceFrames r;
  r.frames.resize(F.rows(), 9);
  r.size.resize(F.rows());
  for (int f = 0; f < F.rows(); ++f) {
    const Face fc = face_of(V, F, f);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.frames(f, 3 * i + j) = fc.frame(i, j);
    r.size[f] = fc.k;
  }
  return r;
}

WorldGaussians bind(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                    const Eigen::VectorXd& pose) {
  validate_binding(V, F, g, pose);
  const int n = g.size();
  WorldGaussians w;
  w.means.resize(n, 3);
  w.covs.resize(n, 6);
  w.opacity.resize(n);
  w.colour = g.colour;
  w.sh1 = g.sh1;
  std::vector<Face> faces(F.rows());
  std::vector<char> have(F.rows(), 0);
  for (int i = 0; i < n; ++i) {
    const int f = g.face[i];
    if (!have[f]) faces[f] = face_of(V, F, f), have[f] = 1;
    const Face& fc = faces[f];
    const Vec3 beta = softmax3(g.bary.row(i).transpose());
    const double l = g.offset[i] + (pose.size() ? g.pose_weights.row(i).dot(pose) : 0.0);
    const Vec3 mu = beta[0] * fc.v[0] + beta[1] * fc.v[1] + beta[2] * fc.v[2] + l * fc.n;
    const Eigen::Vector4d q = g.rotation.row(i).transpose() / g.rotation.row(i).norm();
    const Mat3 R = fc.frame * quat_matrix(q);
    const Vec3 s = g.log_scale.row(i).array().exp().matrix() * fc.k;
    const Mat3 M = R * s.asDiagonal();
    const Mat3 S = M * M.transpose();
    w.means.row(i) = mu.transpose();
    w.covs.row(i) << S(0, 0), S(0, 1), S(0, 2), S(1, 1), S(1, 2), S(2, 2);
    w.opacity[i] = sigmoid(g.opacity[i]);
  }
  return w;
}

BindingGradients bind_backward(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                               const Eigen::VectorXd& pose, const WorldGradients& grad) {
  validate_binding(V, F, g, pose);
  const int n = g.size();
  check_rows("grad.means", grad.means.rows(), grad.means.cols(), n, 3);
  check_rows("grad.covs", grad.covs.rows(), grad.covs.cols(), n, 6);
  check_rows("grad.opacity", grad.opacity.rows(), 1, n, 1);
  check_rows("grad.colour", grad.colour.rows(), grad.colour.cols(), n, 3);
  if (g.sh_degree() == 1) check_rows("grad.sh1", grad.sh1.rows(), grad.sh1.cols(), n, 9);
  BindingGradients out;
  out.params = zeros_like(g);
  if (g.sh_degree() == 1) out.params.sh1 = grad.sh1;
  out.vertices = Eigen::MatrixXd::Zero(V.rows(), 3);
  BoundGaussians& gp = out.params;
  // Gradients reach the face quantities per Gaussian; they are summed per face in Gaussian order, then taken
  // to the vertices face by face (a fixed order: the result does not depend on threads).
  std::vector<Face> faces(F.rows());
  std::vector<char> have(F.rows(), 0);
  struct FaceGrad {
    Vec3 v[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    Vec3 n = Vec3::Zero(), t = Vec3::Zero(), b = Vec3::Zero();
    double k = 0;
  };
  std::vector<FaceGrad> fg(F.rows());
  for (int i = 0; i < n; ++i) {
    const int f = g.face[i];
    if (!have[f]) faces[f] = face_of(V, F, f), have[f] = 1;
    const Face& fc = faces[f];
    FaceGrad& G = fg[f];
    // Recompute the forward quantities.
    const Vec3 beta = softmax3(g.bary.row(i).transpose());
    const double l = g.offset[i] + (pose.size() ? g.pose_weights.row(i).dot(pose) : 0.0);
    const double qn = g.rotation.row(i).norm();
    const Eigen::Vector4d q = g.rotation.row(i).transpose() / qn;
    const Mat3 Rq = quat_matrix(q);
    const Mat3 R = fc.frame * Rq;
    const Vec3 es = g.log_scale.row(i).array().exp().matrix();
    const Vec3 s = es * fc.k;
    // Mean: μ = Σ β_i v_i + l n.
    const Vec3 gmu = grad.means.row(i).transpose();
    Vec3 gbeta;
    for (int c = 0; c < 3; ++c) {
      gbeta[c] = gmu.dot(fc.v[c]);
      G.v[c] += beta[c] * gmu;
    }
    const double gl = gmu.dot(fc.n);
    G.n += l * gmu;
    gp.bary.row(i) = (beta.array() * (gbeta.array() - beta.dot(gbeta))).matrix().transpose();
    gp.offset[i] = gl;
    if (pose.size()) gp.pose_weights.row(i) = gl * pose.transpose();
    // Covariance: Σ = M Mᵀ, M = R diag(s). With G_Σ symmetric (off-diagonals halved), dL/dM = 2 G_Σ M.
    const auto& c6 = grad.covs.row(i);
    const Mat3 GS = detail::symmetric_grad(c6);
    const Mat3 M = R * s.asDiagonal();
    const Mat3 GM = 2.0 * GS * M;
    const Mat3 GR = GM * s.asDiagonal();
    Vec3 gs;
    for (int j = 0; j < 3; ++j) gs[j] = GM.col(j).dot(R.col(j));
    gp.log_scale.row(i) = (gs.array() * s.array()).matrix().transpose();
    G.k += gs.dot(es);
    // R = F_f Rq.
    const Mat3 GF = GR * Rq.transpose();
    const Mat3 GRq = fc.frame.transpose() * GR;
    const Eigen::Vector4d gq = quat_matrix_backward(q, GRq);
    gp.rotation.row(i) = ((gq - q * q.dot(gq)) / qn).transpose();
    G.t += GF.col(0);
    G.b += GF.col(1);
    G.n += GF.col(2);
    // Opacity, colour.
    const double a = sigmoid(g.opacity[i]);
    gp.opacity[i] = grad.opacity[i] * a * (1 - a);
    gp.colour.row(i) = grad.colour.row(i);
  }
  for (int f = 0; f < F.rows(); ++f) {
    if (!have[f]) continue;
    const Face& fc = faces[f];
    FaceGrad G = fg[f];
    // b = n × t.
    G.n += fc.t.cross(G.b);
    G.t += G.b.cross(fc.n);
    // k = (L + A2/L)/2.
    double gL = 0.5 * G.k * (1 - fc.A2 / (fc.L * fc.L));
    double gA2 = 0.5 * G.k / fc.L;
    // t = e1/L, L = |e1|.
    Vec3 ge1 = (G.t - fc.t * fc.t.dot(G.t)) / fc.L + gL * fc.t;
    // n = c/A2, A2 = |c|.
    const Vec3 gc = (G.n - fc.n * fc.n.dot(G.n)) / fc.A2 + gA2 * fc.n;
    // c = e1 × e2.
    ge1 += fc.e2.cross(gc);
    const Vec3 ge2 = gc.cross(fc.e1);
    Vec3 gv[3] = {G.v[0] - ge1 - ge2, G.v[1] + ge1, G.v[2] + ge2};
    for (int c = 0; c < 3; ++c) out.vertices.row(F(f, c)) += gv[c].transpose();
  }
  return out;
}

BoundGaussians init_binding(int faces, int pose_dim, const BindingInit& init) {
  if (faces <= 0) throw InputError("Gaussian binding: init needs a mesh with faces");
  if (init.per_face < 1) throw InputError("Gaussian binding: init per_face must be at least 1");
  if (pose_dim < 0) throw InputError("Gaussian binding: init pose_dim must be non-negative");
  if (!(init.opacity > 0 && init.opacity < 1)) throw InputError("Gaussian binding: init opacity must be in (0, 1)");
  if (!(init.scale_in_plane > 0 && init.scale_normal > 0)) throw InputError("Gaussian binding: init scales must be positive");
  const int n = faces * init.per_face;
  BoundGaussians g;
  g.face.resize(n);
  g.bary.resize(n, 3);
  g.offset = Eigen::VectorXd::Zero(n);
  g.pose_weights = Eigen::MatrixXd::Zero(n, pose_dim);
  g.log_scale.resize(n, 3);
  g.rotation = Eigen::MatrixXd::Zero(n, 4);
  g.rotation.col(0).setOnes();
  g.opacity = Eigen::VectorXd::Constant(n, std::log(init.opacity / (1 - init.opacity)));
  g.colour.resize(n, 3);
  if (init.sh_degree != 0 && init.sh_degree != 1) throw InputError("Gaussian binding: init sh_degree must be 0 or 1");
  if (init.sh_degree == 1) g.sh1 = Eigen::MatrixXd::Zero(n, 9);
  std::mt19937_64 rng(init.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    g.face[i] = i / init.per_face;
    // A uniform point on the triangle (β = (1 − √r1, √r1 (1 − r2), √r1 r2)), as softmax logits log β.
    const double r1 = std::sqrt(u01(rng)), r2 = u01(rng);
    Vec3 beta(1 - r1, r1 * (1 - r2), r1 * r2);
    beta = (beta.array() + 1e-3).matrix() / (1 + 3e-3);  // keep logits finite
    g.bary.row(i) = beta.array().log().matrix().transpose();
    g.log_scale.row(i) << std::log(init.scale_in_plane), std::log(init.scale_in_plane), std::log(init.scale_normal);
    for (int c = 0; c < 3; ++c) g.colour(i, c) = init.colour[c] + init.colour_jitter * (2 * u01(rng) - 1);
  }
  return g;
}

Eigen::VectorXd pose_features(const model::CanonicalModel& cm, const model::PreparedFrame& frame) {
  const int K = cm.K();
  if (frame.keypoints.rows() != K || frame.keypoints.cols() != 3 || static_cast<int>(frame.observed.size()) != K)
    throw InputError("Gaussian binding: frame " + std::to_string(frame.frame) + " of " + frame.session +
                     " does not have the model's " + std::to_string(K) + " keypoints");
  Eigen::VectorXd out = Eigen::VectorXd::Zero(3 * K);
  for (int k = 0; k < K; ++k)
    if (frame.observed[k])
      for (int c = 0; c < 3; ++c) out[3 * k + c] = frame.keypoints(k, c) - cm.p_tilde(k, c);
  return out;
}

BoundGaussians select(const BoundGaussians& g, const std::vector<int>& keep) {
  const int m = static_cast<int>(keep.size());
  BoundGaussians r;
  r.face.resize(m);
  r.bary.resize(m, 3);
  r.offset.resize(m);
  r.pose_weights.resize(m, g.pose_weights.cols());
  r.log_scale.resize(m, 3);
  r.rotation.resize(m, 4);
  r.opacity.resize(m);
  r.colour.resize(m, 3);
  if (g.sh_degree() == 1) r.sh1.resize(m, 9);
  for (int j = 0; j < m; ++j) {
    const int i = keep[j];
    if (i < 0 || i >= g.size()) throw InputError("Gaussian binding: select index " + std::to_string(i) + " out of range");
    if (g.sh_degree() == 1) r.sh1.row(j) = g.sh1.row(i);
    r.face[j] = g.face[i];
    r.bary.row(j) = g.bary.row(i);
    r.offset[j] = g.offset[i];
    r.pose_weights.row(j) = g.pose_weights.row(i);
    r.log_scale.row(j) = g.log_scale.row(i);
    r.rotation.row(j) = g.rotation.row(i);
    r.opacity[j] = g.opacity[i];
    r.colour.row(j) = g.colour.row(i);
  }
  return r;
}

BoundGaussians concatenate(const BoundGaussians& a, const BoundGaussians& b) {
  if (a.pose_dim() != b.pose_dim())
    throw InputError("Gaussian binding: concatenate: pose_weights have " + std::to_string(a.pose_dim()) + " and " +
                     std::to_string(b.pose_dim()) + " columns");
  if (a.sh_degree() != b.sh_degree())
    throw InputError("Gaussian binding: concatenate: SH degrees " + std::to_string(a.sh_degree()) + " and " +
                     std::to_string(b.sh_degree()));
  const int n = a.size() + b.size();
  BoundGaussians r;
  r.face.resize(n);
  r.face << a.face, b.face;
  auto stack = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
    Eigen::MatrixXd z(x.rows() + y.rows(), x.cols());
    z << x, y;
    return z;
  };
  r.bary = stack(a.bary, b.bary);
  r.offset = stack(a.offset, b.offset);
  r.pose_weights = stack(a.pose_weights, b.pose_weights);
  r.log_scale = stack(a.log_scale, b.log_scale);
  r.rotation = stack(a.rotation, b.rotation);
  r.opacity = stack(a.opacity, b.opacity);
  r.colour = stack(a.colour, b.colour);
  if (a.sh_degree() == 1) r.sh1 = stack(a.sh1, b.sh1);
  return r;
}

}  // namespace ratbody::splat
