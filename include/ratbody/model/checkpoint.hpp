// RatBodyFormer checkpoints: one safetensors file (include/ratbody/io/safetensors.hpp) that standard readers
// load. Tensors (all F32):
//   network parameters under their names (docs/model.md), e.g. "encoder.0.attn.q.weight";
//   "canonical.vertices" [n,3] (model units), "canonical.faces" [m,3] (vertex indices, exact in F32 up to 2^24),
//   "canonical.keypoint_places" [K,4] and "canonical.point_places" [N,4] (face, b0, b1, b2),
//   "rat.<i>.c_p" [K], "rat.<i>.t_p" [K,3], "rat.<i>.c_b" [N], "rat.<i>.t_b" [N,3], "rat.<i>.size" [1] (the rat's
//   size read off its keypoints, RatParams::size; absent in checkpoints from before it was kept);
//   training checkpoints also "adam.m.<name>", "adam.v.<name>" and, while weights are averaged, "average.sum.<name>".
// __metadata__ (strings; JSON where structured): "format" = "ratbody-model", "version" = "1", "config" (network
// and model configuration), "keypoint_names", "point_names", "rats" (individual per index), "unit_mm",
// "normalisation" (how frames are brought into model units), and for training checkpoints "training"
// (epoch, steps, best validation).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "ratbody/io/safetensors.hpp"
#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

struct TrainingState {
  int epoch = 0;              // epochs completed
  uint32_t steps = 0;         // optimiser steps taken
  double best_val_mm = -1;    // < 0: none yet
  int best_epoch = -1;
  std::vector<std::vector<float>> adam_m, adam_v;  // per parameter, in Network::parameters() order
  // Weight averaging (TrainOptions::average_epochs): the sum of the weights at the ends of the `averaged` epochs
  // summed so far, per parameter; empty while none is.
  std::vector<std::vector<float>> weight_sum;
  int averaged = 0;
  std::string options_json;   // the training options, so a resumed run can check they are the same
};

void save_checkpoint(const std::string& path, RatBodyFormer& model, const TrainingState* state = nullptr);

// Loads a model onto `be`; InputError naming the file and the field that is missing or wrong. state (if given)
// receives the training state (InputError when the file has none).
std::unique_ptr<RatBodyFormer> load_checkpoint(const std::string& path, Backend& be, TrainingState* state = nullptr);
// The same from a file already read (`path` names it in messages): an embedded model (shipped_model.hpp).
std::unique_ptr<RatBodyFormer> load_checkpoint(const io::SafetensorsFile& file, const std::string& path, Backend& be,
                                               TrainingState* state = nullptr);

}  // namespace ratbody::model
