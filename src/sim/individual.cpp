#include "sim/individual.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "sim/skinning.hpp"

namespace ratbody::sim {

double nose_to_tail_base_mm(double age) {
  // Growth of a laboratory rat's body length, piecewise linear through these (weeks, mm) points.
  static const double pts[][2] = {{5, 140}, {7, 170}, {9, 193}, {11, 212}, {14, 240}};
  if (age <= pts[0][0]) return pts[0][1];
  for (int i = 1; i < 5; ++i)
    if (age <= pts[i][0])
      return pts[i - 1][1] + (pts[i][1] - pts[i - 1][1]) * (age - pts[i - 1][0]) / (pts[i][0] - pts[i - 1][0]);
  return pts[4][1];
}

int paper_marker_count(int age) { return age == 7 ? 58 : age == 9 ? 33 : age == 11 ? 66 : 0; }

namespace {

// Beads go on the trunk: dorsal about 55 %, lateral about 35 %, ventral about 10 %, spaced apart.
std::vector<Marker> place_markers(const Individual& ind, int n, std::mt19937_64& rng) {
  const auto& v = ind.rig.skin.vertices;
  const auto& faces = ind.rig.skin.faces;
  std::vector<int> dorsal, lateral, ventral;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const auto& t = faces[f];
    double trunk = (ind.shape.trunk_weight[t[0]] + ind.shape.trunk_weight[t[1]] + ind.shape.trunk_weight[t[2]]) / 3;
    if (trunk < 0.8) continue;
    Eigen::Vector3d nrm = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]).normalized();
    if (nrm.z() > 0.6) dorsal.push_back(f);
    else if (std::abs(nrm.y()) > 0.6 && std::abs(nrm.z()) < 0.5) lateral.push_back(f);
    else if (nrm.z() < -0.6) ventral.push_back(f);
  }
  int nd = static_cast<int>(std::lround(0.55 * n)), nv = static_cast<int>(std::lround(0.10 * n)), nl = n - nd - nv;
  const char* colours[] = {"red", "black", "orange", "blue"};
  std::vector<Marker> out;
  std::vector<Eigen::Vector3d> placed;
  std::uniform_real_distribution<double> u(0, 1);
  auto pick = [&](const std::vector<int>& pool, int count, const char* region) {
    double spacing = 14.0 * ind.length_mm / 212.0;  // shrinks until the region holds them all
    for (int k = 0, tries = 0; k < count && !pool.empty(); ++tries) {
      if (tries > 400) spacing *= 0.9, tries = 0;
      int f = pool[std::uniform_int_distribution<size_t>(0, pool.size() - 1)(rng)];
      double a = u(rng), b = u(rng);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      Eigen::Vector3d bary(1 - a - b, a, b);
      const auto& t = faces[f];
      Eigen::Vector3d p = bary[0] * v[t[0]] + bary[1] * v[t[1]] + bary[2] * v[t[2]];
      bool far = std::all_of(placed.begin(), placed.end(), [&](const Eigen::Vector3d& q) { return (p - q).norm() > spacing; });
      if (!far) continue;
      placed.push_back(p);
      char id[32];
      std::snprintf(id, sizeof id, "%s%02d", region, k);
      out.push_back({id, f, bary, colours[std::uniform_int_distribution<int>(0, 3)(rng)]});
      ++k;
    }
  };
  pick(dorsal, nd, "d");
  pick(lateral, nl, "l");
  pick(ventral, nv, "v");
  return out;
}

}  // namespace

Individual make_individual(int age_weeks, int n_markers, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Individual ind;
  ind.name = "rat_" + std::to_string(age_weeks) + "w";
  ind.age_weeks = age_weeks;
  ind.seed = seed;
  ind.length_mm = nose_to_tail_base_mm(age_weeks) * (1 + 0.02 * std::clamp(g(rng), -2.0, 2.0));
  // Girth grows a little faster than length in young adults; each rat varies by a few percent.
  ind.girth = (0.92 + 0.1 * (age_weeks - 5) / 9.0) * (1 + 0.04 * std::clamp(g(rng), -2.0, 2.0));
  double mm_per_unit = ind.length_mm / model_nose_to_tail_base();
  ind.rig = rodent_rig().scaled(mm_per_unit);
  ind.shape = make_shape(ind.rig, ind.girth, 1.0, rng());
  ind.markers = place_markers(ind, n_markers, rng);
  return ind;
}

Surface pose_surface(const Individual& ind, const Pose& pose, double t) {
  Surface s;
  s.bodies = forward_kinematics(ind.rig.skeleton, pose);
  s.vertices = skin_vertices(ind.rig.skin, ind.rig.bone_body, s.bodies);
  deform(ind.shape, s.bodies, t, ind.rig.skin.faces, s.vertices);
  return s;
}

Eigen::Vector3d marker_position(const Individual& ind, const Marker& m, const std::vector<Eigen::Vector3d>& v) {
  const auto& t = ind.rig.skin.faces[m.face];
  return m.bary[0] * v[t[0]] + m.bary[1] * v[t[1]] + m.bary[2] * v[t[2]];
}

Eigen::Vector3d marker_normal(const Marker& m, const Individual& ind, const std::vector<Eigen::Vector3d>& v) {
  const auto& t = ind.rig.skin.faces[m.face];
  return (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]).normalized();
}

std::vector<char> tail_vertices(const Individual& ind) {
  std::vector<char> is_tail(ind.rig.skin.vertices.size(), 0);
  for (size_t v = 0; v < is_tail.size(); ++v) {
    double w = 0;
    for (const auto& [b, x] : ind.rig.skin.weights[v])
      if (ind.rig.skin.bone_body[b].rfind("vertebra_C", 0) == 0) w += x;
    is_tail[v] = w > 0.5;
  }
  return is_tail;
}

}  // namespace ratbody::sim
