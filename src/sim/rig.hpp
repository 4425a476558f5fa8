// The rodent ready to pose: MJCF model, welded skin and the skeleton that agrees with the skin, all from the
// assets embedded in the library. Lengths in metres (the files' units) until an individual scales them to mm.
#pragma once
#include <vector>

#include "sim/mjcf.hpp"
#include "sim/skeleton.hpp"
#include "sim/skin.hpp"

namespace ratbody::sim {

struct Rig {
  MjModel model;
  WeldedSkin skin;
  Skeleton skeleton;            // from the skin's bind poses (see skeleton_from_skin)
  std::vector<int> bone_body;   // skin bone -> skeleton body
  double fitted_scale = 1.0;    // bind positions / XML positions
  int body(const std::string& name) const;  // throws std::out_of_range when absent

  Rig scaled(double k) const;   // every length times k (skeleton, skin vertices, bind positions)
};

// Parsed once from the embedded files.
const Rig& rodent_rig();

}  // namespace ratbody::sim
