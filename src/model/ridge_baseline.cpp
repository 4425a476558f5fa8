// Ridge regression in the body frame (include/ratbody/model/ridge_baseline.hpp has the definitions).
#include "ratbody/model/ridge_baseline.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "ratbody/error.hpp"

namespace ratbody::model {

BodyFrameRoles BodyFrameRoles::from_names(const std::vector<std::string>& names) {
  BodyFrameRoles r;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    if (n == "tail_base") r.tail = static_cast<int>(i);
    else if (n == "nose") r.nose = static_cast<int>(i);
    else if (n == "eye_left" || n == "eye_right" || n == "ear_left" || n == "ear_right") r.head.push_back(static_cast<int>(i));
  }
  std::string have;
  for (const auto& n : names) have += (have.empty() ? "" : ", ") + n;
  if (r.tail < 0) throw InputError("ridge baseline: the keypoints (" + have + ") have no tail_base, the body frame's origin");
  if (r.nose < 0 && r.head.empty())
    throw InputError("ridge baseline: the keypoints (" + have + ") have no nose, eye or ear to point the body frame's x axis");
  return r;
}

Eigen::MatrixXd BodyFrame::to_body(const Eigen::MatrixXd& world) const {
  return (world.rowwise() - origin.transpose()) * R;  // rows: Rᵀ(x − o)
}

Eigen::MatrixXd BodyFrame::to_world(const Eigen::MatrixXd& body) const {
  return (body * R.transpose()).rowwise() + origin.transpose();
}

std::optional<BodyFrame> body_frame(const Eigen::MatrixXd& P, const std::vector<bool>& observed, const BodyFrameRoles& roles) {
  if (roles.tail < 0 || !observed[static_cast<size_t>(roles.tail)]) return std::nullopt;
  Eigen::Vector3d head = Eigen::Vector3d::Zero();
  if (roles.nose >= 0 && observed[static_cast<size_t>(roles.nose)]) {
    head = P.row(roles.nose).transpose();
  } else {
    int n = 0;
    for (int i : roles.head)
      if (observed[static_cast<size_t>(i)]) head += P.row(i).transpose(), ++n;
    if (n == 0) return std::nullopt;
    head /= n;
  }
  BodyFrame b;
  b.origin = P.row(roles.tail).transpose();
  Eigen::Vector3d x(head.x() - b.origin.x(), head.y() - b.origin.y(), 0);
  if (!(x.norm() >= 1.0)) return std::nullopt;
  x.normalize();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  b.R.col(0) = x;
  b.R.col(1) = z.cross(x);
  b.R.col(2) = z;
  return b;
}

std::vector<RidgeFrame> ridge_frames(const std::vector<Frame>& frames, const std::vector<std::string>& point_names) {
  std::map<std::string, Eigen::Index> index;
  for (size_t j = 0; j < point_names.size(); ++j) index[point_names[j]] = static_cast<Eigen::Index>(j);
  const auto N = static_cast<Eigen::Index>(point_names.size());
  std::vector<RidgeFrame> out;
  out.reserve(frames.size());
  for (const auto& f : frames) {
    RidgeFrame r;
    r.keypoints = f.keypoints;
    r.observed = f.observed;
    r.points = Eigen::MatrixXd::Zero(N, 3);
    r.mask.assign(static_cast<size_t>(N), false);
    for (const auto& [id, x] : f.markers) {
      const auto it = index.find(f.individual + "/" + id);
      if (it == index.end()) continue;
      r.points.row(it->second) = x.transpose();
      r.mask[static_cast<size_t>(it->second)] = true;
    }
    out.push_back(std::move(r));
  }
  return out;
}

namespace {

struct Sample {
  Eigen::VectorXd raw;          // 3K body coordinates of the keypoints (0 where missing)
  std::vector<bool> observed;   // K
  Eigen::MatrixXd y;            // N×3 body coordinates of the points
  std::vector<bool> mask;       // N
};

void check_frame(const RidgeFrame& f, size_t K, size_t N, const char* what, size_t index) {
  const std::string where = std::string("ridge baseline: ") + what + " frame " + std::to_string(index) + ": ";
  if (static_cast<size_t>(f.keypoints.rows()) != K || f.keypoints.cols() != 3 || f.observed.size() != K)
    throw InputError(where + "keypoints must be " + std::to_string(K) + "×3 with " + std::to_string(K) + " observed flags");
  if (static_cast<size_t>(f.points.rows()) != N || f.points.cols() != 3 || f.mask.size() != N)
    throw InputError(where + "points must be " + std::to_string(N) + "×3 with " + std::to_string(N) + " mask flags");
  for (size_t k = 0; k < K; ++k)
    if (f.observed[k] && !f.keypoints.row(static_cast<Eigen::Index>(k)).allFinite())
      throw InputError(where + "observed keypoint " + std::to_string(k) + " is not finite");
  for (size_t j = 0; j < N; ++j)
    if (f.mask[j] && !f.points.row(static_cast<Eigen::Index>(j)).allFinite())
      throw InputError(where + "labelled point " + std::to_string(j) + " is not finite");
}

std::vector<Sample> samples_of(const std::vector<RidgeFrame>& frames, const BodyFrameRoles& roles) {
  std::vector<Sample> out;
  for (const auto& f : frames) {
    const auto b = body_frame(f.keypoints, f.observed, roles);
    if (!b) continue;
    Sample s;
    const Eigen::MatrixXd kb = b->to_body(f.keypoints);
    s.raw = Eigen::VectorXd::Zero(3 * kb.rows());
    for (Eigen::Index k = 0; k < kb.rows(); ++k)
      if (f.observed[static_cast<size_t>(k)]) s.raw.segment<3>(3 * k) = kb.row(k).transpose();
    s.observed = f.observed;
    s.y = b->to_body(f.points);
    s.mask = f.mask;
    out.push_back(std::move(s));
  }
  return out;
}

// Per λ and point, the fitted (W 3×D, c 3, fitted) on the samples `use` (indices into u / samples).
struct PointFit {
  Eigen::MatrixXd W;
  Eigen::Vector3d c;
  bool fitted = false;
};

std::vector<std::vector<PointFit>> fit_all(const std::vector<Eigen::VectorXd>& u, const std::vector<Sample>& s,
                                           const std::vector<size_t>& use, const std::vector<double>& lambdas, int N) {
  const Eigen::Index D = u.empty() ? 0 : u[0].size();
  std::vector<std::vector<PointFit>> out(lambdas.size(), std::vector<PointFit>(static_cast<size_t>(N)));
  for (int j = 0; j < N; ++j) {
    std::vector<size_t> rows;
    for (size_t i : use)
      if (s[i].mask[static_cast<size_t>(j)]) rows.push_back(i);
    if (rows.empty()) continue;
    const auto n = static_cast<Eigen::Index>(rows.size());
    Eigen::MatrixXd U(n, D), Y(n, 3);
    for (Eigen::Index r = 0; r < n; ++r) U.row(r) = u[rows[static_cast<size_t>(r)]].transpose(), Y.row(r) = s[rows[static_cast<size_t>(r)]].y.row(j);
    const Eigen::VectorXd ubar = U.colwise().mean().transpose();
    const Eigen::Vector3d ybar = Y.colwise().mean().transpose();
    U.rowwise() -= ubar.transpose();
    Y.rowwise() -= ybar.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(U.transpose() * U);
    const Eigen::MatrixXd V = eig.eigenvectors();
    const Eigen::VectorXd e = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::MatrixXd B = V.transpose() * (U.transpose() * Y);  // D×3
    for (size_t l = 0; l < lambdas.size(); ++l) {
      const Eigen::VectorXd inv = (e.array() + lambdas[l] * static_cast<double>(n)).inverse().matrix();
      PointFit& pf = out[l][static_cast<size_t>(j)];
      pf.W = (V * inv.asDiagonal() * B).transpose();  // 3×D
      pf.c = ybar - pf.W * ubar;
      pf.fitted = true;
    }
  }
  return out;
}

// Sum of L2 errors and count of labelled points of samples `on` under one λ's fits.
void score(const std::vector<PointFit>& fits, const std::vector<Eigen::VectorXd>& u, const std::vector<Sample>& s,
           const std::vector<size_t>& on, double& sum, long& count) {
  for (size_t i : on)
    for (size_t j = 0; j < fits.size(); ++j) {
      if (!s[i].mask[j] || !fits[j].fitted) continue;
      sum += (fits[j].W * u[i] + fits[j].c - s[i].y.row(static_cast<Eigen::Index>(j)).transpose()).norm();
      ++count;
    }
}

}  // namespace

Eigen::VectorXd RidgeBaseline::features(const Eigen::MatrixXd& kb, const std::vector<bool>& observed) const {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(mean_.size());
  for (Eigen::Index k = 0; k < kb.rows(); ++k)
    if (observed[static_cast<size_t>(k)])
      for (int c = 0; c < 3; ++c) u(3 * k + c) = (kb(k, c) - mean_(3 * k + c)) / std_(3 * k + c);
  return u;
}

RidgeBaseline RidgeBaseline::fit(const std::vector<std::string>& names, const std::vector<RidgeFrame>& train,
                                 const std::vector<RidgeFrame>& val, const RidgeOptions& options) {
  RidgeBaseline r;
  r.names_ = names;
  r.roles_ = BodyFrameRoles::from_names(names);
  const size_t K = names.size();
  if (train.empty()) throw InputError("ridge baseline: no training frames");
  const size_t N = static_cast<size_t>(train[0].points.rows());
  for (size_t i = 0; i < train.size(); ++i) check_frame(train[i], K, N, "training", i);
  for (size_t i = 0; i < val.size(); ++i) check_frame(val[i], K, N, "validation", i);
  std::vector<double> lambdas = options.lambdas;
  if (lambdas.empty())
    for (int k = 0; k <= 16; ++k) lambdas.push_back(std::pow(10.0, -6.0 + 0.5 * k));
  for (double l : lambdas)
    if (!(l > 0) || !std::isfinite(l)) throw InputError("ridge baseline: every λ must be positive and finite");

  const std::vector<Sample> tr = samples_of(train, r.roles_), va = samples_of(val, r.roles_);
  if (tr.empty()) throw InputError("ridge baseline: no training frame has a tail base and a head keypoint (no body frame)");

  // Standardisation over the training frames where each keypoint is observed.
  const auto D = static_cast<Eigen::Index>(3 * K);
  r.mean_ = Eigen::VectorXd::Zero(D);
  r.std_ = Eigen::VectorXd::Ones(D);
  for (size_t k = 0; k < K; ++k) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    long n = 0;
    for (const auto& s : tr)
      if (s.observed[k]) sum += s.raw.segment<3>(3 * static_cast<Eigen::Index>(k)), ++n;
    if (n == 0) continue;
    const Eigen::Vector3d m = sum / double(n);
    for (const auto& s : tr)
      if (s.observed[k]) sq += (s.raw.segment<3>(3 * static_cast<Eigen::Index>(k)) - m).cwiseAbs2();
    for (int c = 0; c < 3; ++c) {
      r.mean_(3 * static_cast<Eigen::Index>(k) + c) = m(c);
      const double sd = std::sqrt(sq(c) / double(n));
      r.std_(3 * static_cast<Eigen::Index>(k) + c) = sd > 1e-6 ? sd : 1.0;
    }
  }
  // Rounded before use, so what is stored is what was fitted with.
  r.mean_ = r.mean_.cast<float>().cast<double>();
  r.std_ = r.std_.cast<float>().cast<double>();
  auto feats = [&](const std::vector<Sample>& ss) {
    std::vector<Eigen::VectorXd> u;
    for (const auto& s : ss) u.push_back(r.features(s.raw.reshaped<Eigen::RowMajor>(static_cast<Eigen::Index>(K), 3), s.observed));
    return u;
  };
  const std::vector<Eigen::VectorXd> u_tr = feats(tr), u_va = feats(va);
  std::vector<size_t> all(tr.size());
  for (size_t i = 0; i < tr.size(); ++i) all[i] = i;

  // λ: on the validation frames, or on contiguous folds of the training frames.
  std::vector<double> sum(lambdas.size(), 0.0);
  std::vector<long> count(lambdas.size(), 0);
  bool any_val = false;
  for (const auto& s : va) any_val |= std::find(s.mask.begin(), s.mask.end(), true) != s.mask.end();
  if (any_val) {
    const auto fits = fit_all(u_tr, tr, all, lambdas, static_cast<int>(N));
    std::vector<size_t> on(va.size());
    for (size_t i = 0; i < va.size(); ++i) on[i] = i;
    for (size_t l = 0; l < lambdas.size(); ++l) score(fits[l], u_va, va, on, sum[l], count[l]);
    r.on_validation_ = true;
  } else {
    const int F = std::max(2, std::min<int>(options.folds, static_cast<int>(tr.size())));
    for (int f = 0; f < F; ++f) {
      const size_t a = f * tr.size() / F, b = (f + 1) * tr.size() / F;
      std::vector<size_t> in, out;
      for (size_t i = 0; i < tr.size(); ++i) (i >= a && i < b ? out : in).push_back(i);
      if (in.empty() || out.empty()) continue;
      const auto fits = fit_all(u_tr, tr, in, lambdas, static_cast<int>(N));
      for (size_t l = 0; l < lambdas.size(); ++l) score(fits[l], u_tr, tr, out, sum[l], count[l]);
    }
  }
  size_t best = 0;
  for (size_t l = 0; l < lambdas.size(); ++l) {
    const double err = count[l] ? sum[l] / double(count[l]) : std::numeric_limits<double>::infinity();
    r.curve_.emplace_back(lambdas[l], err);
    if (err < r.curve_[best].second) best = l;
  }
  r.lambda_ = lambdas[best];
  r.selection_mm_ = r.curve_[best].second;
  const auto fits = fit_all(u_tr, tr, all, {r.lambda_}, static_cast<int>(N));
  r.weights_.assign(N, Eigen::MatrixXd::Zero(3, D));
  r.bias_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(N), 3);
  r.fitted_.assign(N, false);
  for (size_t j = 0; j < N; ++j) {
    if (!fits[0][j].fitted) continue;
    r.weights_[j] = fits[0][j].W;
    r.bias_.row(static_cast<Eigen::Index>(j)) = fits[0][j].c.transpose();
    r.fitted_[j] = true;
  }
  r.round_to_float();
  return r;
}

void RidgeBaseline::round_to_float() {
  mean_ = mean_.cast<float>().cast<double>();
  std_ = std_.cast<float>().cast<double>();
  for (auto& w : weights_) w = w.cast<float>().cast<double>();
  bias_ = bias_.cast<float>().cast<double>();
  lambda_ = static_cast<double>(static_cast<float>(lambda_));
}

RidgeBaseline RidgeBaseline::from_parts(std::vector<std::string> names, Eigen::VectorXd mean, Eigen::VectorXd std,
                                        std::vector<Eigen::MatrixXd> weights, Eigen::MatrixXd bias, std::vector<bool> fitted,
                                        double lambda) {
  const auto D = static_cast<Eigen::Index>(3 * names.size());
  if (mean.size() != D || std.size() != D) throw InputError("ridge baseline: mean and std must have 3K entries");
  if (static_cast<size_t>(bias.rows()) != weights.size() || bias.cols() != 3 || fitted.size() != weights.size())
    throw InputError("ridge baseline: weights, bias and fitted must have one entry per point");
  for (const auto& w : weights)
    if (w.rows() != 3 || w.cols() != D) throw InputError("ridge baseline: every point's weights must be 3 × 3K");
  if (!(std.array() > 0).all() || !mean.allFinite() || !bias.allFinite())
    throw InputError("ridge baseline: std must be positive, mean and bias finite");
  RidgeBaseline r;
  r.roles_ = BodyFrameRoles::from_names(names);
  r.names_ = std::move(names);
  r.mean_ = std::move(mean), r.std_ = std::move(std);
  r.weights_ = std::move(weights), r.bias_ = std::move(bias), r.fitted_ = std::move(fitted);
  r.lambda_ = lambda;
  r.round_to_float();
  return r;
}

std::optional<Eigen::MatrixXd> RidgeBaseline::predict(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed) const {
  if (static_cast<size_t>(keypoints.rows()) != names_.size() || observed.size() != names_.size())
    throw InputError("ridge baseline: a frame must have " + std::to_string(names_.size()) + " keypoints");
  const auto b = body_frame(keypoints, observed, roles_);
  if (!b) return std::nullopt;
  const Eigen::VectorXd u = features(b->to_body(keypoints), observed);
  Eigen::MatrixXd y(N(), 3);
  for (int j = 0; j < N(); ++j) {
    if (!fitted_[static_cast<size_t>(j)]) {
      y.row(j).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    y.row(j) = (weights_[static_cast<size_t>(j)] * u).transpose() + bias_.row(j);
  }
  return b->to_world(y);
}

}  // namespace ratbody::model
