#include "ratbody/model/dense_surface.hpp"

#include <map>
#include <utility>

namespace ratbody::model {

std::vector<Eigen::MatrixXd> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                            const std::vector<Eigen::MatrixXd>& world, int iterations, double weight) {
  // One factorisation per rat and set of observed keypoints (its rest surface is S̃ at the rat's mean scale); the
  // frames of a group are solved as one batch, warm-started from the scaled rest pose. The observed keypoints
  // pull their places too: the points are the trunk's markers, so without them the head, whose places only the
  // keypoints have, and the paws stay as S̃'s reference pose holds them.
  std::map<std::pair<int, std::vector<bool>>, std::vector<size_t>> groups;
  for (size_t i = 0; i < frames.size(); ++i) groups[{frames[i].rat, frames[i].observed}].push_back(i);
  std::vector<Eigen::MatrixXd> out(frames.size());
  for (const auto& [key, ids] : groups) {
    const auto& [rat, observed] = key;
    geom::ArapConstraints c;
    c.soft = cm.point_places;
    for (int k = 0; k < cm.K(); ++k)
      if (observed[k]) c.soft.push_back(cm.keypoint_places[k]);
    c.soft_weights.assign(c.soft.size(), weight);
    const double scale = cm.rats[rat].c_b.mean();
    const geom::Arap arap(geom::Mesh{cm.surface.V * scale, cm.surface.F}, c);
    std::vector<geom::ArapFrame> targets;
    for (size_t i : ids) {
      Eigen::MatrixXd soft(c.soft.size(), 3);
      soft.topRows(cm.N()) = frames[i].transform.to_model(world[i]);
      for (int k = 0, h = cm.N(); k < cm.K(); ++k)
        if (observed[k]) soft.row(h++) = frames[i].keypoints.row(k);
      targets.push_back({Eigen::MatrixXd(0, 3), std::move(soft)});
    }
    const auto solved = arap.solve(targets, iterations);
    for (size_t g = 0; g < ids.size(); ++g) out[ids[g]] = frames[ids[g]].transform.to_world(solved[g]);
  }
  return out;
}

}  // namespace ratbody::model
