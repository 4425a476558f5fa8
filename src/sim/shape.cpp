#include "sim/shape.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace ratbody::sim {

namespace {
const char* kSpine[] = {"pelvis",     "vertebra_6", "vertebra_5", "vertebra_4",          "vertebra_3",
                        "vertebra_2", "vertebra_1", "torso",      "vertebra_cervical_5", "vertebra_cervical_3",
                        "vertebra_cervical_1"};

bool is_trunk_bone(const std::string& b) {
  // Lumbar and cervical vertebrae, not the caudal ones (tail) nor the atlas/axis (head).
  bool spine = b.rfind("vertebra_", 0) == 0 && b.rfind("vertebra_C", 0) != 0 && b != "vertebra_atlant" && b != "vertebra_axis";
  return b == "torso" || b == "pelvis" || spine;
}

// Sagittal bend of the spine at node i: the angle from (p[i] - p[i-2]) to (p[i+2] - p[i]) about the body's
// left axis, positive when the back rounds (flexion), negative when it straightens or hollows (extension).
double bend(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& left, int i) {
  int n = static_cast<int>(p.size());
  Eigen::Vector3d a = p[i] - p[std::max(i - 2, 0)], b = p[std::min(i + 2, n - 1)] - p[i];
  if (a.norm() < 1e-12 || b.norm() < 1e-12) return 0;
  // The chain runs tail to head; rounding the back turns it about -left, hence the minus.
  return -std::atan2(a.cross(b).dot(left), a.dot(b));
}
}  // namespace

ShapeModel make_shape(const Rig& rig, double girth, double length_unit_mm, std::uint64_t seed) {
  ShapeModel s;
  s.girth = girth;
  for (const char* name : kSpine) s.spine.push_back(rig.body(name));
  Pose rest;
  rest.q.assign(rig.skeleton.joints.size(), 0.0);
  auto world = forward_kinematics(rig.skeleton, rest);
  std::vector<Eigen::Vector3d> sp;
  for (int b : s.spine) sp.push_back(world[b].translation());
  for (size_t i = 0; i < sp.size(); ++i)
    s.rest_bend.push_back(bend(sp, world[s.spine[i]].linear().col(1), static_cast<int>(i)));
  const auto& v = rig.skin.vertices;
  s.rest_vertices = v;
  s.spine_of_vertex.resize(v.size());
  s.trunk_weight.resize(v.size());
  s.breath_weight.resize(v.size());
  int thorax = 6;  // vertebra_1: the ribs sit around it and the torso body
  for (size_t i = 0; i < v.size(); ++i) {
    int best = 0;
    for (size_t k = 1; k < sp.size(); ++k)
      if ((v[i] - sp[k]).squaredNorm() < (v[i] - sp[best]).squaredNorm()) best = static_cast<int>(k);
    s.spine_of_vertex[i] = best;
    double w = 0;
    for (const auto& [b, x] : rig.skin.weights[i])
      if (is_trunk_bone(rig.skin.bone_body[b])) w += x;
    s.trunk_weight[i] = w;
    double d = best - (thorax + 0.5);
    s.breath_weight[i] = w * std::exp(-d * d / 4.0);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  s.fur_mm = 0.25 + 0.1 * u(rng);
  s.breath_hz = 1.3 + 0.6 * u(rng);
  s.breath_phase = 2 * M_PI * u(rng);
  for (int k = 0; k < 12; ++k) {
    Eigen::Vector3d dir(g(rng), g(rng), g(rng));
    double wavelength_mm = 4.0 + 8.0 * u(rng);
    s.fur_waves.push_back({dir.normalized() * (2 * M_PI / (wavelength_mm / length_unit_mm)), 0.3 + 1.5 * u(rng),
                           2 * M_PI * u(rng)});
  }
  s.fur_mm /= length_unit_mm;  // stored in rig units
  return s;
}

std::vector<Eigen::Vector3d> vertex_normals(const std::vector<Eigen::Vector3d>& v,
                                            const std::vector<std::array<int, 3>>& faces) {
  std::vector<Eigen::Vector3d> n(v.size(), Eigen::Vector3d::Zero());
  for (const auto& f : faces) {
    Eigen::Vector3d a = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]);  // area-weighted
    for (int k = 0; k < 3; ++k) n[f[k]] += a;
  }
  for (auto& x : n) {
    double l = x.norm();
    x = l > 0 ? Eigen::Vector3d(x / l) : Eigen::Vector3d::UnitZ();
  }
  return n;
}

void deform(const ShapeModel& s, const std::vector<Eigen::Isometry3d>& body_world, double t,
            const std::vector<std::array<int, 3>>& faces, std::vector<Eigen::Vector3d>& v) {
  std::vector<Eigen::Vector3d> sp;
  for (int b : s.spine) sp.push_back(body_world[b].translation());
  int n = static_cast<int>(sp.size());
  std::vector<double> radial(n);
  std::vector<Eigen::Vector3d> tangent(n);
  for (int i = 0; i < n; ++i) {
    double flex = bend(sp, body_world[s.spine[i]].linear().col(1), i) - s.rest_bend[i];
    radial[i] = s.girth * std::clamp(1.0 + s.flex_gain * flex, 0.85, 1.25);
    tangent[i] = (sp[std::min(i + 1, n - 1)] - sp[std::max(i - 1, 0)]).normalized();
  }
  double breath = s.breath_amplitude * std::sin(2 * M_PI * s.breath_hz * t + s.breath_phase);
  auto normals = vertex_normals(v, faces);
  for (size_t i = 0; i < v.size(); ++i) {
    int k = s.spine_of_vertex[i];
    Eigen::Vector3d r = v[i] - sp[k];
    r -= tangent[k] * tangent[k].dot(r);  // radial part only: the trunk swells, it does not lengthen
    double factor = (radial[k] - 1.0) * s.trunk_weight[i] + breath * s.breath_weight[i];
    double fur = 0;
    for (const auto& w : s.fur_waves) fur += std::sin(w.k.dot(s.rest_vertices[i]) + w.omega * t + w.phase);
    fur *= s.fur_mm / std::sqrt(double(s.fur_waves.size()) / 2.0);
    v[i] += factor * r + fur * normals[i];
  }
}

}  // namespace ratbody::sim
