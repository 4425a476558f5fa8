// The surfaces GaussianRat is bound to: per frame, RatBodyFormer's prediction from the frame's keypoints made into a
// whole surface on S̃'s connectivity (model::dense_surfaces, as `ratbody predict --meshes`), and the frame's pose
// features P̂ (splat::pose_features).
#pragma once
#include <string>
#include <vector>

#include "ratbody/model/frames.hpp"
#include "ratbody/model/ratbodyformer.hpp"
#include "ratbody/splat/train.hpp"

namespace ratbody::splat {

struct FrameSurfaces {
  std::vector<int> frames;          // the frame numbers that could be predicted, in the input's order
  std::vector<SplatFrame> surfaces; // one per entry of `frames`
  int skipped = 0;                  // frames without a heading (too few keypoints)
};

// Frames of one rat (the model's rats are left as they were). A rat the model has not met is predicted as
// `ratbody predict` predicts it: from the met rats' parameters at its size, each point in the guise of the rat
// that carries its bead. InputError when the frames are of several rats.
FrameSurfaces frame_surfaces(model::RatBodyFormer& model, const std::vector<model::Frame>& frames);

}  // namespace ratbody::splat
