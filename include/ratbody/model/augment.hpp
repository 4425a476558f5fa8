// Training augmentation by left-right mirroring (issue 20): a frame reflected through the rat's sagittal plane is
// another plausible frame once every left point is renamed right and back.
//
// The plane is the body frame's x-z plane (ridge_baseline.hpp: origin the tail base, x̂ the floor-projected tail
// base → nose direction, ẑ up): x ↦ o + R diag(1, −1, 1) Rᵀ (x − o). Twins are found by name (mirror_name):
// "_left" ↔ "_right", "Left" ↔ "Right", and a final "L" ↔ "R" after a lower-case letter ("ShoulderL" ↔ "ShoulderR").
// A keypoint or marker whose twin name is not among the known names is taken to lie on the midline and keeps its
// name (so "SpineL", the lower spine, stays itself where there is no "SpineR"). That assumption is the user's to
// make: on beads with arbitrary ids (the simulator's d00, d01, ...) mirroring is wrong and must not be asked for.
#pragma once
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ratbody/model/frames.hpp"
#include "ratbody/model/ridge_baseline.hpp"

namespace ratbody::model {

// The name's left-right twin by the rules above; nullopt when it has no left or right in it.
std::optional<std::string> mirror_name(const std::string& name);

// `f` mirrored: keypoints (by `keypoint_names`, their twins among them) and labelled markers (their twins among
// `marker_ids`) reflected and renamed. nullopt when the frame has no body frame.
std::optional<Frame> mirror_frame(const Frame& f, const std::vector<std::string>& keypoint_names,
                                  const std::set<std::string>& marker_ids);

}  // namespace ratbody::model
