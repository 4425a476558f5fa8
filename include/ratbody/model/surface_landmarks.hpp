// Landmarks of the canonical surface S̃ beyond the model's ten keypoints, found on the mesh itself so that any S̃
// (a dataset's canonical.ply, the shipped template) has them: the tail's middle and its end. A user's skeleton that
// has such points (DANNCE's Tail(mid), Tail(end)) names them in its keypoint map ("surface_landmarks"), and the
// dense surface is pulled onto them (dense_surface.hpp): without them the tail keeps the reference pose's shape.
//
// The tail's end is the vertex farthest from the tail base among those geodesically closer to it than to the nose
// (a rat's tail is longer than its hind legs); a point F of the way along the tail is the vertex F of the way along
// the shortest edge path from the tail base's place to the end. A skeleton whose last tail point is not the tip
// (DANNCE's mouse22 Tail(end) lies about 51 mm from the base) names it by its share of the tail: "tail:0.6".
#pragma once
#include <string>
#include <vector>

#include "ratbody/model/canonical.hpp"

namespace ratbody::model {

// The places on cm.surface of `names`, the landmark names a keypoint map may give ("surface_landmarks"):
// "tail:F", the point F (0 < F <= 1) of the tail's length from its base; "tail_middle" (F = 0.5) and "tail_end"
// (F = 1). Another name is an InputError naming it.
// InputError when cm has no nose or tail_base keypoint, or the mesh gives no tail.
std::vector<geom::SurfacePoint> surface_landmark_places(const CanonicalModel& cm, const std::vector<std::string>& names);

}  // namespace ratbody::model
