// Where on the body each dense point is (include/ratbody/model/point_locations.hpp).
#include "ratbody/model/point_locations.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "ratbody/error.hpp"

namespace ratbody::model {
namespace {

Eigen::Vector3d mean_row(const Eigen::MatrixXd& P, const std::vector<int>& rows) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (int i : rows) m += P.row(i).transpose();
  return m / static_cast<double>(rows.size());
}

// Six times the mesh's signed volume: positive when its triangles face outwards (geom::Mesh's convention). A
// surface read from a user's file may be wound the other way; the normals are turned to face out either way.
double signed_volume6(const geom::Mesh& m) {
  double v = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    v += a.dot(b.cross(c));
  }
  return v;
}

}  // namespace

std::string body_side_name(BodySide side) {
  switch (side) {
    case BodySide::dorsal: return "dorsal";
    case BodySide::ventral: return "ventral";
    case BodySide::left_lateral: return "left lateral";
    case BodySide::right_lateral: return "right lateral";
  }
  return "";
}

std::vector<PointLocation> point_locations(const CanonicalModel& cm) {
  if (cm.K() == 0) throw InputError("point locations: the model has no keypoints to name a landmark by");
  if (cm.N() == 0) throw InputError("point locations: the model has no dense points");
  if (cm.p_tilde.rows() != cm.K() || cm.b_tilde.rows() != cm.N() || static_cast<int>(cm.point_places.size()) != cm.N())
    throw InputError("point locations: the model's canonical places do not match its keypoints and points");
  const HeadingRoles roles = heading_roles(cm.keypoint_names);  // InputError when the names give no axis

  // The body frame (model units; S̃ faces +x there). Without a head or the tail base, the axis is the model's
  // facing +x; without a left/right pair, left is +z × axis (the model's up stands in for dorsal).
  Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  if (!roles.head.empty() && !roles.rear.empty()) a = mean_row(cm.p_tilde, roles.head) - mean_row(cm.p_tilde, roles.rear);
  if (a.norm() < 1e-12) throw InputError("point locations: the model's head and tail_base places coincide");
  a.normalize();
  Eigen::Vector3d l = Eigen::Vector3d::Zero();
  for (const auto& [left, right] : roles.lateral) l += (cm.p_tilde.row(left) - cm.p_tilde.row(right)).transpose();
  l -= a * a.dot(l);
  if (l.norm() < 1e-9 * std::max(1.0, cm.p_tilde.norm())) l = Eigen::Vector3d::UnitZ().cross(a);
  if (l.norm() < 1e-12) throw InputError("point locations: the model's keypoints give no left/right direction");
  l.normalize();
  const Eigen::Vector3d d = a.cross(l);
  // The sagittal plane passes through the axis; the rear keypoint (or the keypoints' mean) is on it.
  const Eigen::Vector3d origin =
      roles.rear.empty() ? Eigen::Vector3d(cm.p_tilde.colwise().mean().transpose()) : mean_row(cm.p_tilde, roles.rear);
  // The body's length along the axis, tail base to head (without both, none: along_body is left 0, not labelled).
  const bool has_length = !roles.head.empty() && !roles.rear.empty();
  const double length = has_length ? (mean_row(cm.p_tilde, roles.head) - origin).dot(a) : 0;

  // Side from the surface normal, not from the point's direction from the axis: a straight head–rear line runs
  // high in the trunk (it joins the ears to the base of the tail), so measured from it half of the simulator's
  // dorsal beads read as lateral; the skin's own facing does not depend on where the axis is drawn. Measured on
  // the shipped model (tests/test_model_point_locations.cpp): of the simulator's beads, placed by their
  // normal in the rig's standing pose, dorsal 65/86 dorsal (the other 21 face 47-67 degrees from d: lateral),
  // lateral 54/55 lateral, ventral 16/16 ventral.
  const double flip = signed_volume6(cm.surface) < 0 ? -1 : 1;
  const double cos_half = std::cos(kDorsalVentralHalfAngleDeg * M_PI / 180);
  std::vector<PointLocation> out(cm.N());
  for (int j = 0; j < cm.N(); ++j) {
    const geom::SurfacePoint& sp = cm.point_places[j];
    if (sp.face < 0 || sp.face >= cm.surface.num_faces())
      throw InputError("point locations: point " + cm.point_names[j] + " lies on no face of the canonical surface");
    const Eigen::Vector3d v0 = cm.surface.V.row(cm.surface.F(sp.face, 0)), v1 = cm.surface.V.row(cm.surface.F(sp.face, 1)),
                          v2 = cm.surface.V.row(cm.surface.F(sp.face, 2));
    Eigen::Vector3d n = flip * (v1 - v0).cross(v2 - v0);
    n -= a * a.dot(n);  // across the axis: a normal along the axis (snout tip, rump) keeps its small sideways part
    const Eigen::Vector3d p = cm.b_tilde.row(j).transpose();
    PointLocation& loc = out[j];
    const double along_d = n.norm() > 0 ? n.dot(d) / n.norm() : 0;
    if (along_d >= cos_half) loc.side = BodySide::dorsal;
    else if (along_d <= -cos_half) loc.side = BodySide::ventral;
    else loc.side = (p - origin).dot(l) >= 0 ? BodySide::left_lateral : BodySide::right_lateral;
    int nearest = 0;
    for (int k = 1; k < cm.K(); ++k)
      if ((cm.p_tilde.row(k).transpose() - p).squaredNorm() < (cm.p_tilde.row(nearest).transpose() - p).squaredNorm()) nearest = k;
    loc.landmark = cm.keypoint_names[nearest];
    loc.landmark_mm = (cm.p_tilde.row(nearest).transpose() - p).norm() * cm.unit_mm;
    char mm[32];
    std::snprintf(mm, sizeof mm, "%.0f", loc.landmark_mm);
    loc.label = body_side_name(loc.side) + ", near " + loc.landmark + " (" + mm + " mm)";
    if (has_length && length > 0) {
      loc.along_body = (p - origin).dot(a) / length;
      char along[64];
      std::snprintf(along, sizeof along, ", %.0f%% of the way to the head", 100 * loc.along_body);
      loc.label += along;
    }
  }
  return out;
}

}  // namespace ratbody::model
