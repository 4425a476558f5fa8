// Keypoint dropout, a training augmentation (issue 20): a pose estimator misses keypoints (an occluded paw, a
// low-scored ear), and a model that only ever saw complete frames meets missing ones first at prediction time.
#pragma once
#include <random>

#include "ratbody/model/frames.hpp"

namespace ratbody::model {

// Marks each observed keypoint of `f` missing with probability `p`, keeping at least `keep` observed (the
// draws that would go below are not applied). The keypoint's coordinates are zeroed, as a reader leaves a
// missing one. Returns how many were dropped.
int drop_keypoints(Frame& f, double p, int keep, std::mt19937_64& rng);

}  // namespace ratbody::model
