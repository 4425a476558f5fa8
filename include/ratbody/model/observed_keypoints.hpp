// Keypoints a lab's skeleton does not have (issue 19, item 2; DANNCE's rat and mouse skeletons have no eyes): a
// dataset may list keypoints that no frame observes. The model cannot place such a keypoint on S̃ (its place comes
// from the reference frames), so `ratbody train` and `ratbody eval` leave them out of the dataset's list, and a
// model is trained on the keypoints the data has. Removing a keypoint no row names changes no frame.
#pragma once
#include <string>
#include <vector>

#include "ratbody/data/dataset.hpp"

namespace ratbody::model {

// Removes from d.keypoint_names every keypoint that no row of d.keypoints names; returns the removed names in the
// list's order. InputError (naming dataset.json and keypoints.csv) when fewer than 3 keypoints would remain, with
// the keypoints that are observed.
std::vector<std::string> drop_unobserved_keypoints(data::Dataset& d);

}  // namespace ratbody::model
