// Pose novelty against reference frames (include/ratbody/model/pose_novelty.hpp has the definitions).
#include "ratbody/model/pose_novelty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ratbody/error.hpp"

namespace ratbody::model {

namespace {

// The frame's keypoints in its body frame (float, NaN rows where missing); nullopt without a body frame.
std::optional<Eigen::MatrixXf> body_pose(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed,
                                         const BodyFrameRoles& roles) {
  const auto frame = body_frame(keypoints, observed, roles);
  if (!frame) return std::nullopt;
  Eigen::MatrixXf pose = frame->to_body(keypoints).cast<float>();
  for (Eigen::Index k = 0; k < pose.rows(); ++k)
    if (!observed[static_cast<size_t>(k)] || k == roles.tail || !pose.row(k).allFinite())
      pose.row(k).setConstant(std::numeric_limits<float>::quiet_NaN());
  return pose;
}

}  // namespace

PoseNovelty PoseNovelty::fit(const std::vector<std::string>& keypoint_names, const std::vector<Frame>& reference,
                             int max_reference) {
  if (max_reference < 1) throw InputError("pose novelty: max_reference must be at least 1");
  PoseNovelty n;
  n.names_ = keypoint_names;
  n.roles_ = BodyFrameRoles::from_names(keypoint_names);
  std::vector<Eigen::MatrixXf> all;
  for (const auto& f : reference) {
    if (f.keypoints.rows() != static_cast<Eigen::Index>(keypoint_names.size()))
      throw InputError("pose novelty: a reference frame has " + std::to_string(f.keypoints.rows()) + " keypoints, the list " +
                       std::to_string(keypoint_names.size()));
    if (auto p = body_pose(f.keypoints, f.observed, n.roles_)) all.push_back(std::move(*p));
  }
  if (all.empty()) throw InputError("pose novelty: no reference frame has a body frame (a tail base and a head point)");
  const size_t m = std::min(all.size(), static_cast<size_t>(max_reference));
  for (size_t i = 0; i < m; ++i) n.poses_.push_back(all[i * all.size() / m]);
  return n;
}

std::optional<double> PoseNovelty::novelty_mm(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed) const {
  if (keypoints.rows() != static_cast<Eigen::Index>(names_.size()) || observed.size() != names_.size())
    throw InputError("pose novelty: a frame has " + std::to_string(keypoints.rows()) + " keypoints, the model " +
                     std::to_string(names_.size()));
  const auto q = body_pose(keypoints, observed, roles_);
  if (!q) return std::nullopt;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& r : poses_) {
    double sum = 0;
    int common = 0;
    for (Eigen::Index k = 0; k < r.rows(); ++k) {
      if (std::isnan(r(k, 0)) || std::isnan((*q)(k, 0))) continue;
      sum += double((r.row(k) - q->row(k)).squaredNorm());
      ++common;
    }
    if (common >= 3) best = std::min(best, sum / common);
  }
  if (!std::isfinite(best)) return std::nullopt;
  return std::sqrt(best);
}

std::vector<std::optional<double>> PoseNovelty::novelty_mm(const std::vector<Frame>& frames) const {
  std::vector<std::optional<double>> out;
  out.reserve(frames.size());
  for (const auto& f : frames) out.push_back(novelty_mm(f.keypoints, f.observed));
  return out;
}

PoseNovelty::Stored PoseNovelty::stored() const {
  Stored out;
  out.poses.reserve(poses_.size() * names_.size() * 3);
  out.observed.reserve(poses_.size() * names_.size());
  for (const auto& p : poses_)
    for (Eigen::Index k = 0; k < p.rows(); ++k) {
      const bool seen = !std::isnan(p(k, 0));
      out.observed.push_back(seen ? 1.0f : 0.0f);
      for (int c = 0; c < 3; ++c) out.poses.push_back(seen ? p(k, c) : 0.0f);
    }
  return out;
}

PoseNovelty PoseNovelty::from_stored(std::vector<std::string> keypoint_names, const Stored& stored) {
  PoseNovelty n;
  n.roles_ = BodyFrameRoles::from_names(keypoint_names);
  const size_t K = keypoint_names.size();
  n.names_ = std::move(keypoint_names);
  const size_t M = K == 0 ? 0 : stored.observed.size() / K;
  if (K == 0 || M == 0 || stored.observed.size() != M * K || stored.poses.size() != M * K * 3)
    throw InputError("pose novelty: " + std::to_string(stored.poses.size()) + " stored coordinates and " +
                     std::to_string(stored.observed.size()) + " observed flags are not frames of " + std::to_string(K) +
                     " keypoints (× 3 and × 1)");
  for (size_t i = 0; i < M; ++i) {
    Eigen::MatrixXf p(static_cast<Eigen::Index>(K), 3);
    for (size_t k = 0; k < K; ++k) {
      const float flag = stored.observed[i * K + k];
      if (flag != 0.0f && flag != 1.0f) throw InputError("pose novelty: an observed flag is " + std::to_string(flag) + ", not 0 or 1");
      for (int c = 0; c < 3; ++c) {
        const float v = stored.poses[(i * K + k) * 3 + static_cast<size_t>(c)];
        if (flag == 1.0f && !std::isfinite(v)) throw InputError("pose novelty: a stored coordinate is not finite");
        p(static_cast<Eigen::Index>(k), c) = flag == 1.0f ? v : std::numeric_limits<float>::quiet_NaN();
      }
    }
    n.poses_.push_back(std::move(p));
  }
  return n;
}

std::optional<double> quantile_of(const std::vector<std::optional<double>>& values, double q) {
  std::vector<double> v;
  for (const auto& x : values)
    if (x) v.push_back(*x);
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const double at = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(at));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (at - double(lo)) * (v[hi] - v[lo]);
}

}  // namespace ratbody::model
