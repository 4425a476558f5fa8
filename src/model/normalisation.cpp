#include "ratbody/model/normalisation.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "ratbody/error.hpp"

namespace ratbody::model {
namespace {

Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

// Mean of the observed rows among `ids`; nullopt when none is observed.
std::optional<Eigen::Vector3d> mean_of(const Eigen::MatrixXd& P, const std::vector<bool>& obs, const std::vector<int>& ids) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i : ids)
    if (obs[i]) sum += P.row(i).transpose(), ++n;
  if (n == 0) return std::nullopt;
  return sum / n;
}

}  // namespace

Eigen::MatrixXd FrameTransform::to_model(const Eigen::MatrixXd& world) const {
  const Eigen::Matrix3d R = rot_z(-theta);
  Eigen::MatrixXd out = ((world.rowwise() - origin.transpose()) * R.transpose()) / scale;
  return out.rowwise() + offset.transpose();
}

Eigen::MatrixXd FrameTransform::to_world(const Eigen::MatrixXd& model) const {
  const Eigen::Matrix3d R = rot_z(theta);
  Eigen::MatrixXd out = ((model.rowwise() - offset.transpose()) * scale) * R.transpose();
  return out.rowwise() + origin.transpose();
}

HeadingRoles heading_roles(const std::vector<std::string>& names) {
  auto find = [&](const std::string& n) {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return static_cast<int>(i);
    return -1;
  };
  HeadingRoles r;
  for (const char* n : {"nose", "eye_left", "eye_right", "ear_left", "ear_right"})
    if (int i = find(n); i >= 0) r.head.push_back(i);
  if (int i = find("tail_base"); i >= 0) r.rear.push_back(i);
  for (auto [l, rr] : {std::pair{"ear_left", "ear_right"}, std::pair{"paw_back_left", "paw_back_right"}}) {
    int a = find(l), b = find(rr);
    if (a >= 0 && b >= 0) r.lateral.push_back({a, b});
  }
  if ((r.head.empty() || r.rear.empty()) && r.lateral.empty())
    throw InputError("keypoints: a heading needs nose/eyes/ears and tail_base, or ear_left/ear_right or "
                     "paw_back_left/paw_back_right among the keypoint names");
  return r;
}

std::optional<double> heading(const Eigen::MatrixXd& P, const std::vector<bool>& obs, const HeadingRoles& roles) {
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  auto head = mean_of(P, obs, roles.head), rear = mean_of(P, obs, roles.rear);
  if (head && rear) f += (*head - *rear).head<2>();
  Eigen::Vector2d lat = Eigen::Vector2d::Zero();
  int pairs = 0;
  for (auto [l, r] : roles.lateral)
    if (obs[l] && obs[r]) lat += (P.row(l) - P.row(r)).transpose().head<2>(), ++pairs;
  // Facing +x, left is +y: forward is the left−right axis turned by −90°. Weighted ×2: the ears are close.
  if (pairs) f += 2.0 * Eigen::Vector2d(lat.y(), -lat.x()) / pairs;
  if (f.norm() < 1e-9) return std::nullopt;
  return std::atan2(f.y(), f.x());
}

std::optional<FrameTransform> frame_transform(const Eigen::MatrixXd& P, const std::vector<bool>& obs,
                                              const HeadingRoles& roles, const Eigen::MatrixXd& canonical, double scale) {
  auto th = heading(P, obs, roles);
  if (!th) return std::nullopt;
  FrameTransform t;
  t.theta = *th;
  t.scale = scale;
  int n = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if (obs[i]) t.origin += P.row(i).transpose(), t.offset += canonical.row(i).transpose(), ++n;
  t.origin /= n;
  t.offset /= n;
  return t;
}

}  // namespace ratbody::model
