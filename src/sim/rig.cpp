#include "sim/rig.hpp"

#include <stdexcept>

#include "sim/assets.hpp"
#include "sim/skinning.hpp"

namespace ratbody::sim {

int Rig::body(const std::string& name) const {
  int b = skeleton.body(name);
  if (b < 0) throw std::out_of_range("rig: no body '" + name + "'");
  return b;
}

Rig Rig::scaled(double k) const {
  Rig r = *this;
  r.skeleton = skeleton.scaled(k);
  for (auto& v : r.skin.vertices) v *= k;
  for (auto& p : r.skin.bind_pos) p *= k;
  return r;
}

const Rig& rodent_rig() {
  static const Rig rig = [] {
    Rig r;
    r.model = parse_mjcf(rodent_xml(), "rodent.xml (embedded)");
    r.skin = weld(read_skn(rodent_skin(), "rodent_walker_skin.skn (embedded)"));
    r.skeleton = skeleton_from_skin(r.model, r.skin, &r.fitted_scale);
    r.bone_body = bone_bodies(r.skeleton, r.skin);
    return r;
  }();
  return rig;
}

}  // namespace ratbody::sim
