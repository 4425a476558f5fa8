// Per-frame surfaces for GaussianRat (include/ratbody/splat/surfaces.hpp).
#include "ratbody/splat/surfaces.hpp"

#include "ratbody/error.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/new_rat.hpp"

namespace ratbody::splat {

FrameSurfaces frame_surfaces(model::RatBodyFormer& m, const std::vector<model::Frame>& frames) {
  FrameSurfaces out;
  if (frames.empty()) return out;
  auto& cm = m.canonical();
  const std::string rat = frames.front().individual;
  for (const auto& f : frames)
    if (f.individual != rat) throw InputError("splat: frames of several rats (" + rat + ", " + f.individual + ")");
  const std::vector<model::RatParams> met = cm.rats;
  std::vector<model::Guise> guises;
  const bool new_rat = cm.rat_index(rat) < 0;
  if (new_rat) {
    cm.rats.push_back(cm.new_rat_params(rat, frames, met));
    guises = model::new_rat_guises(cm, rat, cm.rats.back().size, met);
  }
  try {
    const auto prepared = m.prepare(frames, &out.skipped);
    auto points = m.predict_world(prepared);
    model::predict_in_guises(m, cm.rat_index(rat), guises, frames, prepared, points);
    const auto V = model::dense_surfaces(cm, prepared, points);
    for (size_t k = 0; k < prepared.size(); ++k) {
      out.frames.push_back(prepared[k].frame);
      out.surfaces.push_back({V[k], pose_features(cm, prepared[k])});
    }
  } catch (...) {
    cm.rats = met;
    throw;
  }
  cm.rats = met;
  return out;
}

}  // namespace ratbody::splat
