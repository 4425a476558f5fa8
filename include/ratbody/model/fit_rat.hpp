// Optimising a rat's C_B, T_B on L_s + L_p with the network fixed (DESIGN.md, "Training" every T epochs and
// "Inference for a new rat"). The network's output δ is computed once per round and held fixed (the gradient
// does not flow back through the network's inputs), so a round is a small optimisation over 4N numbers:
//
//   min_{c_b, t_b}  (1/F) Σ_frames [ L_s(world(c_b ⊙ (δ + b̂ + t_b)))  +  w_p · s · L_p(c_b ⊙ (δ + b̂ + t_b)) ]
//
// L_s in pixels, L_p in mm (s = mm per model unit), Adam on the host in double; C_P, T_P stay as they are.
#pragma once
#include <vector>

#include "ratbody/model/losses.hpp"

namespace ratbody::model {

struct FitOptions {
  int steps = 60;
  double lr = 2e-3;           // model units per step (Adam)
  double weight_p = 1.0;      // w_p
  int max_frames = 64;        // frames used per round (evenly spaced among those with masks)
};

struct FitReport {
  int frames = 0;
  double silhouette_before = 0, silhouette_after = 0;  // L_s, pixels
  double consistency_before = 0, consistency_after = 0;  // L_p, mm
};

// The frames a round uses, with their silhouettes: up to `max_frames` frames of `rat`, one per (session,
// frame) (noisy training copies share their masks), evenly spaced among those whose masks exist. Only these
// masks are read: a paper-preset rat has thousands of frames of 15 views, far too many to hold.
struct FitSet {
  std::vector<const PreparedFrame*> frames;
  std::vector<std::vector<SilhouetteView>> views;
};
FitSet load_fit_set(const std::vector<PreparedFrame>& frames, int rat, int max_frames, const std::string& dataset_dir,
                    const sim::Calibration& calibration);

// frames: prepared frames of one rat (rat index `rat`); views[i]: the silhouettes of frames[i] (frames with no
// views are skipped). Updates model.canonical().rats[rat].c_b, t_b (rounded to float, so checkpoints hold
// them exactly).
FitReport fit_rat_params(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& frames,
                         const std::vector<std::vector<SilhouetteView>>& views, const FitOptions& options);

}  // namespace ratbody::model
