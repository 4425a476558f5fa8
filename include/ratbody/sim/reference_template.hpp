// The template rat that a dataset without canonical.ply starts from: the simulator's default rat (the shipped
// dm_control skin, welded) in its reference pose, standing on the hind feet. The model does not run the
// simulator for it: the library ships it as an asset (assets/template/, read by model/template_canonical),
// and this is the command that makes that asset, so it can be remade and checked bit for bit.
#pragma once
#include <string>

namespace ratbody::sim {

// Writes DIR/rat_reference_pose.ply (binary PLY, mm, the simulator's world) and DIR/rat_reference_keypoints.csv
// (`keypoint,vertex`: the keypoints as vertices of that mesh), each through a temporary name.
void write_reference_template(const std::string& dir);

}  // namespace ratbody::sim
