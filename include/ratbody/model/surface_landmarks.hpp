// Landmarks of the canonical surface S̃ beyond the model's ten keypoints, found on the mesh itself so that any S̃
// (a dataset's canonical.ply, the shipped template) has them: the tail's middle and its end. A user's skeleton that
// has such points (DANNCE's Tail(mid), Tail(end)) names them in its keypoint map ("surface_landmarks"), and the
// dense surface is pulled onto them (dense_surface.hpp): without them the tail keeps the reference pose's shape.
//
// The tail is what lies geodesically closer to the tail base than to the nose and farthest from the tail base (a
// rat's tail is longer than its hind legs): its end is that farthest vertex, its middle the vertex halfway along
// the shortest edge path from the tail base's place to the end.
#pragma once
#include <string>
#include <vector>

#include "ratbody/model/canonical.hpp"

namespace ratbody::model {

// The landmark names a keypoint map may give ("surface_landmarks"): tail_middle, tail_end.
const std::vector<std::string>& surface_landmark_names();

// The places on cm.surface of `names` (each one of surface_landmark_names(), else InputError naming it).
// InputError when cm has no nose or tail_base keypoint, or the mesh gives no tail.
std::vector<geom::SurfacePoint> surface_landmark_places(const CanonicalModel& cm, const std::vector<std::string>& names);

}  // namespace ratbody::model
