// One session of `ratbody predict`: read its keypoint file, predict every frame (in chunks, with a progress
// line), and write surface.csv, surface.h5, points/ (and meshes/) into a folder, then surface.json, which says
// what they are (docs/input-formats.md, "Outputs"). The caller stages the folder (cli/predict_outputs.hpp).
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli/predict_inputs.hpp"
#include "cli/smoothing_choice.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::cli {

// What every session of one run shares.
struct PredictSettings {
  std::string model_path, map_path;  // absolute (an ensemble's: its members' paths joined by commas); map_path "" without a map
  io::KeypointFormat format = io::KeypointFormat::automatic;
  std::optional<io::KeypointMap> map;
  io::KeypointReadOptions read;
  std::optional<FrameRange> frames;
  bool meshes = false, guises = true;
  bool novelty_gate = false;  // --novelty-gate: fade a ridge-guess model's correction out on novel frames
  model::FloorBound floor;  // with meshes: the floor the dense surface may not go through (--floor)
  SmoothingRequest smoothing;
  std::string rat = "rat";  // the individual's name
  // What was asked, as surface.json records it; a run that resumes a folder compares it (cmd_predict).
  nlohmann::json request;
};

// BadInput when the model cannot be run on what the map gives: a model keypoint that is not one of ratbody's
// names, fewer than 3 of the model's keypoints given, or none of the pairs its heading needs. Prints a line
// naming the model's keypoints the map leaves out (missing in every frame).
void check_map_gives_model_keypoints(const model::CanonicalModel& cm, const PredictSettings& s);

struct SessionResult {
  size_t frames = 0, predicted = 0;
  int skipped = 0;  // frames without enough keypoints
  double seconds = 0;
};

// Predicts `in` with `models` (one, or an ensemble's members) into `dir` (which exists and is empty). The models'
// rats are as before afterwards.
SessionResult predict_session(const std::vector<model::RatBodyFormer*>& models, const PredictSettings& s, const SessionInput& in,
                              const std::filesystem::path& dir);
inline SessionResult predict_session(model::RatBodyFormer& m, const PredictSettings& s, const SessionInput& in,
                                     const std::filesystem::path& dir) {
  return predict_session(std::vector<model::RatBodyFormer*>{&m}, s, in, dir);
}

}  // namespace ratbody::cli
