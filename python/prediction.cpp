#include "prediction.hpp"

#include <cmath>
#include <set>

#include "ratbody/error.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/keypoint_smoothing.hpp"
#include "ratbody/model/new_rat.hpp"

namespace ratbody::python {
namespace {

// The request's keypoints as the model's frames: a keypoint is observed when none of its coordinates is NaN.
std::vector<model::Frame> frames_of(const PredictionRequest& r, int K) {
  const size_t F = r.frames.size();
  if (r.xyz.size() != F * K * 3)
    throw InputError("predict: " + std::to_string(r.xyz.size()) + " coordinates for " + std::to_string(F) + " frames of " +
                     std::to_string(K) + " keypoints (expected frames x " + std::to_string(K) + " x 3)");
  if (F == 0) throw InputError("predict: no frames");
  std::set<int> seen;
  std::vector<model::Frame> frames(F);
  for (size_t f = 0; f < F; ++f) {
    if (!seen.insert(r.frames[f]).second)
      throw InputError("predict: frame number " + std::to_string(r.frames[f]) + " is given twice");
    model::Frame& fr = frames[f];
    fr.session = "predict", fr.individual = r.individual, fr.frame = r.frames[f];
    fr.keypoints = Eigen::MatrixXd::Zero(K, 3);
    fr.observed.assign(K, false);
    for (int k = 0; k < K; ++k) {
      const double* p = &r.xyz[(f * K + k) * 3];
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) continue;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        throw InputError("predict: keypoint " + std::to_string(k) + " of frame " + std::to_string(r.frames[f]) +
                         " is infinite (use NaN for a missing keypoint)");
      fr.observed[k] = true;
      for (int c = 0; c < 3; ++c) fr.keypoints(k, c) = p[c];
    }
  }
  return frames;
}

std::vector<double> smooth(const PredictionRequest& r, int K, std::vector<model::Frame>& frames) {
  if (r.smoothing == PredictionRequest::Smoothing::off) return {};
  model::KeypointSmoothing s{std::vector<double>(K, r.smoothing_sigma_frames), 2};
  if (r.smoothing == PredictionRequest::Smoothing::sigma &&
      !(std::isfinite(r.smoothing_sigma_frames) && r.smoothing_sigma_frames >= 0 && r.smoothing_sigma_frames <= 1000))
    throw InputError("predict: the smoothing sigma must be in [0, 1000] frames, got " + std::to_string(r.smoothing_sigma_frames));
  if (r.smoothing == PredictionRequest::Smoothing::automatic) s = model::choose_keypoint_smoothing(frames, s.degree).smoothing;
  model::smooth_keypoints(frames, s);
  return s.sigma_frames;
}

// The met rats as they were before the call: a new rat's parameters are for this call only.
struct RestoreRats {
  model::CanonicalModel& cm;
  std::vector<model::RatParams> met;
  ~RestoreRats() { cm.rats = met; }
};

}  // namespace

PredictionResult predict(model::RatBodyFormer& m, const PredictionRequest& r) {
  model::CanonicalModel& cm = m.canonical();
  const int K = cm.K(), N = cm.N();
  std::vector<model::Frame> frames = frames_of(r, K);
  PredictionResult out;
  out.frames = r.frames;
  out.smoothing_sigma_frames = smooth(r, K, frames);

  const RestoreRats restore{cm, cm.rats};
  std::vector<model::Guise> guises;
  out.new_rat = cm.rat_index(r.individual) < 0;
  if (out.new_rat) {
    cm.rats.push_back(cm.new_rat_params(r.individual, frames, restore.met));
    if (r.new_rat_guises) guises = model::new_rat_guises(cm, r.individual, cm.rats.back().size, restore.met);
  }
  const int rat = cm.rat_index(r.individual);
  out.size = cm.rats[rat].size;
  out.guises = static_cast<int>(guises.size());

  const auto prepared = m.prepare(frames);
  auto points = m.predict_world(prepared);
  model::predict_in_guises(m, rat, guises, frames, prepared, points);

  // prepare keeps the frames' order and leaves out those it cannot predict: match them back by frame number.
  const size_t F = frames.size();
  out.points.assign(F * N * 3, std::nanf(""));
  out.predicted.assign(F, 0);
  std::vector<size_t> row(prepared.size());
  for (size_t k = 0, f = 0; k < prepared.size(); ++k, ++f) {
    while (frames[f].frame != prepared[k].frame) ++f;
    row[k] = f;
    out.predicted[f] = 1;
    for (int j = 0; j < N; ++j)
      for (int c = 0; c < 3; ++c) out.points[(f * N + j) * 3 + c] = static_cast<float>(points[k](j, c));
  }
  if (r.meshes) {
    const auto V = model::dense_surfaces(cm, prepared, points);
    const size_t nv = cm.surface.num_vertices();
    out.vertices.assign(F * nv * 3, std::nanf(""));
    for (size_t k = 0; k < prepared.size(); ++k)
      for (size_t v = 0; v < nv; ++v)
        for (int c = 0; c < 3; ++c) out.vertices[(row[k] * nv + v) * 3 + c] = static_cast<float>(V[k](v, c));
  }
  return out;
}

}  // namespace ratbody::python
