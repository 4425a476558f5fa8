#include "ratbody/model/dense_surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <utility>

#include "ratbody/geom/arap.hpp"

namespace ratbody::model {
namespace {

// A vertex as a surface point (a face holding it, weight 1 at its corner).
std::vector<geom::SurfacePoint> vertex_places(const geom::Mesh& mesh) {
  std::vector<geom::SurfacePoint> p(mesh.num_vertices());
  std::vector<char> seen(mesh.num_vertices(), 0);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.F(f, c);
      if (seen[v]) continue;
      seen[v] = 1;
      p[v].face = f;
      p[v].bary = Eigen::Vector3d::Zero();
      p[v].bary(c) = 1.0;
    }
  return p;
}

std::vector<int> paw_keypoints(const CanonicalModel& cm) {
  std::vector<int> paws;
  for (int k = 0; k < cm.K(); ++k)
    if (cm.keypoint_names[k].rfind("paw_", 0) == 0) paws.push_back(k);
  return paws;
}

// The floor in the frame's model units (z), NaN when the frame has none.
double floor_in_model(const FloorBound& floor, const PreparedFrame& p, const std::vector<int>& paws) {
  double z = std::numeric_limits<double>::quiet_NaN();
  if (floor.source == FloorBound::Source::stated) {
    z = p.transform.to_model(Eigen::RowVector3d(0.0, 0.0, floor.z_mm))(0, 2);
  } else if (floor.source == FloorBound::Source::lowest_paw) {
    for (int k : paws)
      if (p.observed[k] && !(p.keypoints(k, 2) >= z)) z = p.keypoints(k, 2);
  }
  return z;
}

}  // namespace

std::vector<DenseSurface> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                         const std::vector<Eigen::MatrixXd>& world, const DenseSurfaceOptions& o) {
  const SurfaceTargets* lm = o.targets;
  const int L = lm ? static_cast<int>(lm->places.size()) : 0;
  if (lm && (lm->names.size() != lm->places.size() || lm->world.size() != frames.size()))
    throw std::invalid_argument("dense_surfaces: the landmarks need one name and place each and one target set per frame");
  // Which landmarks a frame observes (finite targets).
  auto landmarks_seen = [&](size_t i) {
    std::vector<bool> seen(L, false);
    for (int l = 0; l < L; ++l) seen[l] = lm->world[i].rows() == L && lm->world[i].row(l).allFinite();
    return seen;
  };

  // One factorisation per rat and set of observed keypoints and landmarks (its rest surface is S̃ at the rat's mean
  // scale); the frames of a group are solved as one batch, warm-started from the scaled rest pose. The observed
  // keypoints pull their places too: the points are the trunk's markers, so without them the head, whose places
  // only the keypoints have, and the paws stay as S̃'s reference pose holds them.
  using Key = std::tuple<int, std::vector<bool>, std::vector<bool>>;
  std::map<Key, std::vector<size_t>> groups;
  for (size_t i = 0; i < frames.size(); ++i) groups[{frames[i].rat, frames[i].observed, landmarks_seen(i)}].push_back(i);
  const std::vector<int> paws = paw_keypoints(cm);
  const std::vector<geom::SurfacePoint> at_vertex =
      o.floor.source == FloorBound::Source::none ? std::vector<geom::SurfacePoint>{} : vertex_places(cm.surface);
  std::vector<DenseSurface> out(frames.size());
  for (const auto& [key, ids] : groups) {
    const auto& [rat, observed, seen] = key;
    geom::ArapConstraints c;
    c.soft = cm.point_places;
    c.soft_weights.assign(c.soft.size(), o.weight);
    for (int k = 0; k < cm.K(); ++k)
      if (observed[k]) c.soft.push_back(cm.keypoint_places[k]), c.soft_weights.push_back(o.weight);
    for (int l = 0; l < L; ++l)
      if (seen[l]) c.soft.push_back(lm->places[l]), c.soft_weights.push_back(o.target_weight);
    const double scale = cm.rats[rat].c_b.mean();
    const geom::Mesh rest{cm.surface.V * scale, cm.surface.F};
    const geom::Arap arap(rest, c);
    std::vector<geom::ArapFrame> targets;
    for (size_t i : ids) {
      Eigen::MatrixXd soft(c.soft.size(), 3);
      soft.topRows(cm.N()) = frames[i].transform.to_model(world[i]);
      int h = cm.N();
      for (int k = 0; k < cm.K(); ++k)
        if (observed[k]) soft.row(h++) = frames[i].keypoints.row(k);
      for (int l = 0; l < L; ++l)
        if (seen[l]) soft.row(h++) = frames[i].transform.to_model(lm->world[i].row(l));
      targets.push_back({Eigen::MatrixXd(0, 3), std::move(soft)});
    }
    const auto solved = arap.solve(targets, o.iterations);

    for (size_t g = 0; g < ids.size(); ++g) {
      const PreparedFrame& p = frames[ids[g]];
      DenseSurface& d = out[ids[g]];
      Eigen::MatrixXd V = solved[g];
      const double floor = floor_in_model(o.floor, p, paws);
      d.floor_mm = std::numeric_limits<double>::quiet_NaN();
      if (std::isfinite(floor)) {
        d.floor_mm = p.transform.to_world(Eigen::RowVector3d(0.0, 0.0, floor))(0, 2);
        // The bound, in model units; vertices below it join the active set and are pulled onto it, their x, y kept.
        const double bound = floor - o.floor.margin_mm / p.transform.scale;
        std::vector<int> held;
        std::vector<char> is_held(V.rows(), 0);
        for (int round = 0; round <= o.floor_rounds; ++round) {
          std::vector<int> fresh;
          for (Eigen::Index v = 0; v < V.rows(); ++v)
            if (V(v, 2) < bound && !is_held[v]) fresh.push_back(static_cast<int>(v));
          if (round == 0) d.below_floor = static_cast<int>(fresh.size());
          if (fresh.empty() || round == o.floor_rounds) break;
          for (int v : fresh) held.push_back(v), is_held[v] = 1;
          geom::ArapConstraints cf = c;
          geom::ArapFrame tf = targets[g];
          tf.soft_targets.conservativeResize(c.soft.size() + held.size(), 3);
          for (size_t a = 0; a < held.size(); ++a) {
            cf.soft.push_back(at_vertex[held[a]]);
            cf.soft_weights.push_back(o.floor_weight);
            tf.soft_targets.row(c.soft.size() + a) << V(held[a], 0), V(held[a], 1), bound;
          }
          V = geom::Arap(rest, cf).solve(tf, o.iterations, V);
        }
        d.held_on_floor = static_cast<int>(held.size());
      }
      d.vertices = p.transform.to_world(V);
    }
  }
  return out;
}

std::vector<Eigen::MatrixXd> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                            const std::vector<Eigen::MatrixXd>& world, int iterations, double weight) {
  DenseSurfaceOptions o;
  o.iterations = iterations, o.weight = weight;
  std::vector<Eigen::MatrixXd> out;
  for (auto& d : dense_surfaces(cm, frames, world, o)) out.push_back(std::move(d.vertices));
  return out;
}

}  // namespace ratbody::model
