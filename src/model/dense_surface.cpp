#include "ratbody/model/dense_surface.hpp"

#include <map>

namespace ratbody::model {

std::vector<Eigen::MatrixXd> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                            const std::vector<Eigen::MatrixXd>& world, int iterations, double weight) {
  // One factorisation per rat (its rest surface is S̃ at the rat's mean scale); the frames of a rat are solved
  // as one batch, warm-started from the scaled rest pose.
  std::map<int, std::vector<size_t>> by_rat;
  for (size_t i = 0; i < frames.size(); ++i) by_rat[frames[i].rat].push_back(i);
  std::vector<Eigen::MatrixXd> out(frames.size());
  geom::ArapConstraints c;
  c.soft = cm.point_places;
  c.soft_weights.assign(cm.point_places.size(), weight);
  for (const auto& [rat, ids] : by_rat) {
    const double scale = cm.rats[rat].c_b.mean();
    const geom::Arap arap(geom::Mesh{cm.surface.V * scale, cm.surface.F}, c);
    std::vector<geom::ArapFrame> targets;
    for (size_t i : ids) targets.push_back({Eigen::MatrixXd(0, 3), frames[i].transform.to_model(world[i])});
    const auto solved = arap.solve(targets, iterations);
    for (size_t g = 0; g < ids.size(); ++g) out[ids[g]] = frames[ids[g]].transform.to_world(solved[g]);
  }
  return out;
}

}  // namespace ratbody::model
