// Model.predict's C++ side (python/prediction.hpp): the request as model::predict_sequence takes it, its chunks
// gathered into whole-session arrays for NumPy.
#include "prediction.hpp"

#include <algorithm>

#include "ratbody/model/predict_sequence.hpp"

namespace ratbody::python {

PredictionResult predict(const std::vector<model::RatBodyFormer*>& models, const PredictionRequest& r) {
  model::KeypointSequence seq{r.frames, r.xyz};
  model::SequenceOptions o;
  o.individual = r.individual;
  o.new_rat_guises = r.new_rat_guises;
  o.meshes = r.meshes;
  o.floor = r.floor;
  using S = model::SequenceOptions::Smoothing;
  o.smoothing = r.smoothing == PredictionRequest::Smoothing::off ? S::off
                : r.smoothing == PredictionRequest::Smoothing::automatic ? S::automatic
                                                                           : S::sigma;
  o.smoothing_sigma_frames = r.smoothing_sigma_frames;
  PredictionResult out;
  const model::CanonicalModel& cm = models.front()->canonical();
  const size_t F = r.frames.size(), N = static_cast<size_t>(cm.N()), nv = static_cast<size_t>(cm.surface.num_vertices());
  const auto summary = model::predict_sequence(models, seq, o, [&](const model::SequenceChunk& c) {
    if (c.first == 0) {  // sizes known once the keypoints were checked
      out.points.reserve(F * N * 3), out.predicted.reserve(F);
      if (!c.spread_mm.empty()) out.spread_mm.reserve(F * N);
      if (r.meshes) out.vertices.reserve(F * nv * 3);
    }
    out.points.insert(out.points.end(), c.points.begin(), c.points.end());
    out.predicted.insert(out.predicted.end(), c.predicted.begin(), c.predicted.end());
    out.spread_mm.insert(out.spread_mm.end(), c.spread_mm.begin(), c.spread_mm.end());
    out.vertices.insert(out.vertices.end(), c.vertices.begin(), c.vertices.end());
  });
  out.frames = r.frames;
  out.new_rat = summary.new_rat;
  out.size = summary.size;
  out.guises = summary.guises;
  out.smoothing_sigma_frames = summary.smoothing_sigma_frames;
  return out;
}

}  // namespace ratbody::python
