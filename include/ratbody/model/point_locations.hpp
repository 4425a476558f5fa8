// Where on the body each of a model's dense points is (issue 19, item 6): which side of the body it is on and the
// keypoint landmark nearest to it, so that a lab reads "dorsal, near tail_base (12 mm)" instead of a bead id.
//
// Computed once from the canonical model (S̃, its keypoint places p̃ and point places b̃), in the model's body
// frame: the axis a = head − rear (head = mean of the places of the nose, eyes and ears the model has, rear =
// tail_base: the roles the normalisation uses, model/normalisation.hpp), the left direction l = the mean of the
// left − right pairs (ears, hind paws) made orthogonal to a, and dorsal d = a × l (up for a standing rat, +z
// up; backwards for the rearing template, whose back faces −x). S̃ is whatever pose its rat had, so +z is not
// dorsal in general.
#pragma once
#include <string>
#include <vector>

#include "ratbody/model/canonical.hpp"

namespace ratbody::model {

enum class BodySide { dorsal, ventral, left_lateral, right_lateral };
// "dorsal", "ventral", "left lateral", "right lateral".
std::string body_side_name(BodySide side);

struct PointLocation {
  BodySide side = BodySide::dorsal;
  std::string landmark;     // the nearest keypoint landmark (a keypoint name of the model)
  double landmark_mm = 0;   // its straight-line distance from the point on S̃, mm at the model's canonical size
  // Where along the body: the point projected onto the axis, 0 at the tail base, 1 at the head (beyond them: < 0,
  // > 1). The model's ten keypoints leave the trunk 50-60 mm from any of them; this says where on the trunk.
  double along_body = 0;
  std::string label;        // "dorsal, near tail_base (12 mm), 20% of the way to the head"
};

// The angle between a point's surface normal (projected across the axis) and d within which it is dorsal, and
// between it and −d within which it is ventral; otherwise it is lateral, on the side of the sagittal plane
// (through the axis, spanned by a and d) where the point lies. 45°: four equal sectors.
inline constexpr double kDorsalVentralHalfAngleDeg = 45;

// One location per dense point (cm.N(), in cm.point_names' order). InputError when the model has no keypoints,
// no points, or keypoints that give no axis (no head keypoint and tail_base, or no left/right pair).
std::vector<PointLocation> point_locations(const CanonicalModel& cm);

}  // namespace ratbody::model
