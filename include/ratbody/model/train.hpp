// Training RatBodyFormer (DESIGN.md, "Training"): mini-batches of frames, AdamW with a warm-up and a cosine
// learning-rate schedule; each epoch the network on L_3D + λ_p L_p with C, T fixed; every `ct_every` epochs
// C_P, T_P, C_B, T_B of every rat on L_s + L_p with the network fixed (fit_rat.hpp; the training and validation
// frames' initial guesses are re-solved for the new C_P after the round); the validation error in mm after
// each epoch; the best model kept; a training checkpoint after every epoch, from which an interrupted run
// resumes and ends with the same weights as an uninterrupted one; optionally, new-rat practice (below).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/fit_rat.hpp"

namespace ratbody::model {

struct TrainOptions {
  int epochs = 100;
  int batch = 16;
  double lr = 1e-3;             // peak learning rate
  int warmup_epochs = 3;        // linear warm-up, then cosine decay to lr · final_lr_fraction
  double final_lr_fraction = 0.05;
  double weight_decay = 1e-4;
  double lambda_p = 0.1;        // weight of L_p against L_3D
  uint64_t seed = 1;            // shuffling
  int ct_every = 50;            // epochs between C, T rounds (0: never)
  // New-rat practice: the fraction of the training frames that, each epoch, enter the network with the parameters a
  // rat the model has not met starts from (CanonicalModel::new_rat_params over all the met rats, at the rat's own
  // size) instead of the rat's own. Eval and predict give a new rat exactly those inputs, which the rats' own
  // parameters drift away from as the C, T rounds fit them; practice trains the network on them (0: none).
  double new_rat_practice = 0;
  // Weight averaging (issue 20): with N > 0 the network's weights at the ends of the last N epochs are averaged
  // (after the last C, T round when N <= ct_every), and the average is kept when its validation error is below the
  // best single epoch's (or when there are no validation frames). 0: the best epoch alone.
  int average_epochs = 0;
  FitOptions fit;
  std::string out;              // best model (safetensors), written when the run ends; until then it is out + ".best",
                                // and the training checkpoint is out + ".train"
  bool resume = false;
  std::string dataset_dir;      // for masks (L_s); empty: no C, T rounds
  const data::Calibration* calibration = nullptr;
  std::string to_json() const;  // what must agree for --resume
};

struct EpochReport {
  int epoch = 0, epochs = 0;
  double train_l3d_mm = 0, train_lp_mm = 0;
  double val_mm = -1, best_val_mm = -1;  // -1: no validation frames
  int best_epoch = -1;
  double lr = 0, seconds = 0, eta_seconds = 0;
  bool fitted = false;  // a C, T round ran before this epoch
  double fit_silhouette_before = 0, fit_silhouette_after = 0;
};

struct TrainResult {
  std::vector<EpochReport> epochs;
  double best_val_mm = -1;
  int best_epoch = -1;
  // With weight averaging: the averaged weights' validation error (-1: none), and whether they were kept.
  double average_val_mm = -1;
  bool kept_average = false;
};

// Mean L2 error in mm of the model on prepared frames (their targets), and the same for the initial guess.
struct Errors {
  double model_mm = 0, initial_mm = 0;
  int points = 0;
};
Errors evaluate_frames(RatBodyFormer& model, const std::vector<PreparedFrame>& frames);

TrainResult train(RatBodyFormer& model, const std::vector<PreparedFrame>& train_frames,
                  const std::vector<PreparedFrame>& val_frames, const TrainOptions& options,
                  const std::function<void(const EpochReport&)>& progress = {});

}  // namespace ratbody::model
