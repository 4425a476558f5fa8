// What the Python module's Model.predict does, in plain C++ (no Python types): keypoints of one rat, frames × K × 3
// with NaN for missing, to surface points and, when asked, whole surfaces on the canonical connectivity, with one
// model or an ensemble. The library's model::predict_sequence, as `ratbody predict` calls it, so the two give the
// same bytes.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::python {

struct PredictionRequest {
  std::vector<double> xyz;      // F × K × 3, mm, +z up, the model's keypoint order; NaN: not observed
  std::vector<int> frames;      // F frame numbers, distinct (they order the frames in time for the smoothing)
  std::string individual = "rat";
  bool new_rat_guises = true;   // a new rat's points each in the guise of the met rat that carries its bead
  bool meshes = false;          // also the dense surface of every predicted frame
  model::FloorBound floor;      // with meshes: the floor the dense surface may not go through
  // Keypoint smoothing in time before predicting: off, automatic (σ per keypoint by cross-validation), or one σ in
  // frames for every keypoint.
  enum class Smoothing { off, automatic, sigma } smoothing = Smoothing::off;
  double smoothing_sigma_frames = 0;
};

struct PredictionResult {
  std::vector<int> frames;         // F, as requested
  std::vector<float> points;       // F × N × 3, mm; NaN in frames that could not be predicted
  std::vector<uint8_t> predicted;  // F: 1 where the frame had enough keypoints to be predicted
  std::vector<float> vertices;     // F × V × 3 when meshes were asked for (NaN in frames not predicted), else empty
  std::vector<float> spread_mm;    // F × N for an ensemble: each point's RMS distance of the members from their mean; else empty
  bool new_rat = false;            // the individual was not one the model met
  double size = 0;                 // the rat's size read off its keypoints (new rats), else its trained size
  int guises = 0;                  // guises its points were predicted in (new rats with new_rat_guises)
  std::vector<double> smoothing_sigma_frames;  // the σ each keypoint was smoothed with (empty when not smoothed)
};

// InputError on keypoints of the wrong size, infinite coordinates, repeated frame numbers, or a smoothing σ out
// of range. The models are the same after the call as before (a new rat's parameters are not kept), also when it throws.
PredictionResult predict(const std::vector<model::RatBodyFormer*>& models, const PredictionRequest& request);

}  // namespace ratbody::python
