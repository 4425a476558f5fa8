// A whole body surface per frame on the canonical connectivity: S̃ (scaled to the rat) deformed by ARAP so its
// point places b̃_j land on the predicted points and its keypoint places p̃_i on the frame's observed keypoints
// (soft constraints, equal weights). What `ratbody predict
// --meshes` writes: a mesh a lab can load anywhere, with S̃'s faces.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

// frames and their predictions x in world mm (as RatBodyFormer::predict_world gives); returns the deformed
// vertices of S̃ per frame, world mm.
std::vector<Eigen::MatrixXd> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                            const std::vector<Eigen::MatrixXd>& world_points, int iterations = 10,
                                            double weight = 10.0);

}  // namespace ratbody::model
