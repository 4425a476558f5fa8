#include "ratbody/model/keypoint_smoothing.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace ratbody::model {
namespace {

using Track = std::map<int, size_t>;  // frame number → index into the frames

std::vector<Track> tracks_of(const std::vector<Frame>& frames) {
  std::map<std::pair<std::string, std::string>, Track> by_rat;
  for (size_t i = 0; i < frames.size(); ++i)
    if (!by_rat[{frames[i].session, frames[i].individual}].emplace(frames[i].frame, i).second)
      throw std::invalid_argument("smooth_keypoints: frame " + std::to_string(frames[i].frame) + " of " + frames[i].session + "/" +
                                  frames[i].individual + " appears twice");
  std::vector<Track> out;
  for (auto& [key, t] : by_rat) out.push_back(std::move(t));
  return out;
}

struct LocalFit {
  Eigen::RowVector3d value;
  double self_weight = 1;  // the fitted value's weight on the point's own observation (the smoother's leverage)
};

// The local polynomial fit of keypoint k's track at frame f0 (where k is observed). Works in u = (f − f0)/σ,
// which keeps the normal equations well scaled.
LocalFit fit_at(const std::vector<Frame>& frames, const Track& track, int f0, Eigen::Index k, double sigma, int degree) {
  const int reach = static_cast<int>(std::floor(3 * sigma)), n = degree + 1;  // |u| <= 3
  // At most a parabola: fixed-capacity matrices, no allocation per neighbour.
  using Normal = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using Basis = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
  using Rhs = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, 3, 3>;
  Normal A = Normal::Zero(n, n);
  Rhs b = Rhs::Zero(n, 3);
  int used = 0;
  for (auto it = track.lower_bound(f0 - reach); it != track.end() && it->first <= f0 + reach; ++it) {
    const Frame& g = frames[it->second];
    if (!g.observed[k]) continue;
    const double u = (it->first - f0) / sigma, w = std::exp(-0.5 * u * u);
    Basis phi(n);
    for (int p = 0; p < n; ++p) phi(p) = p == 0 ? 1.0 : phi(p - 1) * u;
    A += w * phi * phi.transpose();
    b += w * phi * g.keypoints.row(k);
    ++used;
  }
  // Too few neighbours for the polynomial (a short track, a gap): a lower degree.
  for (int m = std::min(n, used); m >= 1; --m) {
    const Normal Am = A.topLeftCorner(m, m);
    Eigen::LDLT<Normal> ldlt(Am);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9 * ldlt.vectorD().maxCoeff())) continue;
    // value = e₀ᵀ A⁻¹ Σ w φ y; the own point has u = 0, φ = e₀, w = 1, so its weight is (A⁻¹)₀₀.
    const Basis e0 = ldlt.solve(Basis::Unit(m, 0));
    const Rhs coef = ldlt.solve(Rhs(b.topRows(m)));
    return {coef.row(0), e0(0)};
  }
  return {frames[track.at(f0)].keypoints.row(k), 1};
}

void check(const KeypointSmoothing& s, Eigen::Index K) {
  if (s.degree < 0 || s.degree > 2) throw std::invalid_argument("smooth_keypoints: degree must be 0, 1 or 2");
  if (static_cast<Eigen::Index>(s.sigma_frames.size()) != K)
    throw std::invalid_argument("smooth_keypoints: " + std::to_string(s.sigma_frames.size()) + " sigmas for " + std::to_string(K) + " keypoints");
  for (double sg : s.sigma_frames)
    if (!(std::isfinite(sg) && sg >= 0)) throw std::invalid_argument("smooth_keypoints: sigma must be a finite number >= 0 (frames)");
}

}  // namespace

void smooth_keypoints(std::vector<Frame>& frames, const KeypointSmoothing& s) {
  if (frames.empty()) return;
  const Eigen::Index K = frames.front().keypoints.rows();
  check(s, K);
  const auto tracks = tracks_of(frames);
  const std::vector<Frame> source = frames;  // every fit reads the unsmoothed keypoints
  for (const auto& track : tracks)
    for (const auto& [f0, i0] : track)
      for (Eigen::Index k = 0; k < K; ++k)
        if (source[i0].observed[k] && s.sigma_frames[k] > 0)
          frames[i0].keypoints.row(k) = fit_at(source, track, f0, k, s.sigma_frames[k], s.degree).value;
}

SmoothingChoice choose_keypoint_smoothing(const std::vector<Frame>& frames, int degree, const std::vector<double>& grid) {
  const Eigen::Index K = frames.empty() ? 0 : frames.front().keypoints.rows();
  for (double sg : grid)
    if (!(std::isfinite(sg) && sg > 0)) throw std::invalid_argument("choose_keypoint_smoothing: every sigma of the grid must be > 0");
  SmoothingChoice c;
  c.smoothing.degree = degree;
  c.smoothing.sigma_frames.assign(K, 0);
  c.cv_rms_mm.assign(K, std::numeric_limits<double>::quiet_NaN());
  check(c.smoothing, K);
  const auto tracks = tracks_of(frames);
  // A file may hold every n-th frame of its video (DANNCE's sampleID): the grid is in steps of the tracks.
  std::vector<int> steps;
  for (const auto& track : tracks)
    for (auto it = track.begin(); std::next(it) != track.end(); ++it) steps.push_back(std::next(it)->first - it->first);
  double step = 1;
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    step = steps[steps.size() / 2];
  }
  for (Eigen::Index k = 0; k < K; ++k) {
    double best = std::numeric_limits<double>::infinity();
    for (double grid_sigma : grid) {
      const double sg = grid_sigma * step;
      double sum = 0;
      long n = 0;
      for (const auto& track : tracks)
        for (const auto& [f0, i0] : track) {
          if (!frames[i0].observed[k]) continue;
          const LocalFit fit = fit_at(frames, track, f0, k, sg, degree);
          if (fit.self_weight > 1 - 1e-6) continue;  // no neighbours: nothing to predict it from
          sum += (frames[i0].keypoints.row(k) - fit.value).squaredNorm() / std::pow(1 - fit.self_weight, 2);
          ++n;
        }
      if (n > 0 && std::sqrt(sum / n) < best) best = std::sqrt(sum / n), c.smoothing.sigma_frames[k] = sg, c.cv_rms_mm[k] = best;
    }
  }
  return c;
}

}  // namespace ratbody::model
