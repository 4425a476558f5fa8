// Optimising a rat's parameters on L_s + L_p with the network fixed (DESIGN.md, "Training" every T epochs and
// "Inference for a new rat"), Adam on the host in double over the round's frames:
//
//   min  (1/F) Σ_frames [ L_s(world(x)) + w_c · L_c(world(x)) + w_p · s · L_p(x) ] + w_r · R,   x = c_B ⊙ (δ + b̂ + t_B),
//        δ = Network(f_p = [P'/c_P − (p̃ + t_P), …], f_b = [b̂ − (b̃ + t_B), …])
//
// L_s in pixels, L_p in mm (s = mm per model unit). R, the prior, is the parameters' squared drift from where
// the round began, in mm² (s² [mean_j (Δc_Bj² + |Δt_Bj|²) + mean_k (Δc_Pk² + |Δt_Pk|²)]). L_s only pushes points
// that fall outside a mask inwards, and is nearly flat once they are inside, while Adam's steps are about lr
// whatever the gradient's size: without R a test-time round drifts where the silhouettes say nothing. L_c, the
// contour term (contour_loss.hpp; keypoint_params form only), is what pushes outwards: the points seen edge-on
// where the round starts must project onto their masks' boundaries.
// Two forms (FitOptions::keypoint_params):
//  - true: over c_P, t_P, c_B, t_B; every step runs the network forward and backward over the round's frames,
//    and the gradient flows back through its inputs f_p (to c_P, t_P) and f_b (to t_B) as well as through x
//    (to c_B, t_B). The ARAP initial guess b̂, which depends on c_P (P' = x_model/c_P), is held fixed within
//    the round (re-solving ARAP per step costs a solve per frame); train() re-solves it for every frame
//    after the round (RatBodyFormer::refresh), and eval prepares its frames after the test-time round.
//  - false (the earlier round): over c_B, t_B only, δ computed once and held fixed; C_P, T_P stay.
#pragma once
#include <vector>

#include "ratbody/model/losses.hpp"

namespace ratbody::model {

struct FitOptions {
  int steps = 60;
  double lr = 2e-3;           // model units per step (Adam)
  double weight_p = 1.0;      // w_p
  double weight_prior = 0.0;  // w_r, px per mm² (0: no prior)
  double weight_contour = 0.0;  // w_c, px per px² (0: no contour term; used with keypoint_params only)
  double contour_tau = 8.0;     // τ of L_c, px
  double contour_max_cos = 0.2; // a (point, view) pair is on the contour when |n̂ · r̂| is below this
  int max_frames = 64;        // frames used per round (evenly spaced among those with masks)
  bool keypoint_params = true;  // also c_P, t_P, through the network's inputs (above)
  // The points L_s and L_c are measured on (keypoint_params form; empty: all N). A new rat's round in a met rat's
  // guise (new_rat.hpp) fits the parameters for the points that guise predicts. L_p stays over all N points: it
  // holds the body's shape together, and the guise's points' neighbours are other rats' points.
  std::vector<int> points;
};

struct FitReport {
  int frames = 0;
  double silhouette_before = 0, silhouette_after = 0;  // L_s, pixels
  double consistency_before = 0, consistency_after = 0;  // L_p, mm
  double prior_after = 0;                                 // R, mm² (0 where the round began)
  double contour_before = 0, contour_after = 0;           // L_c, px² (0 without the contour term)
};

// The frames a round uses, with their silhouettes: up to `max_frames` frames of `rat`, one per (session,
// frame) (noisy training copies share their masks), evenly spaced among those whose masks exist. Only these
// masks are read: a paper-preset rat has thousands of frames of 15 views, far too many to hold.
struct FitSet {
  std::vector<const PreparedFrame*> frames;
  std::vector<std::vector<SilhouetteView>> views;
};
FitSet load_fit_set(const std::vector<PreparedFrame>& frames, int rat, int max_frames, const std::string& dataset_dir,
                    const data::Calibration& calibration);

// frames: prepared frames of one rat (rat index `rat`); views[i]: the silhouettes of frames[i] (frames with no
// views are skipped). Updates model.canonical().rats[rat].c_b, t_b and, with keypoint_params, c_p, t_p
// (rounded to float, so checkpoints hold them exactly). The frames' b̂ are not changed (see above).
FitReport fit_rat_params(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& frames,
                         const std::vector<std::vector<SilhouetteView>>& views, const FitOptions& options);

// The objective of a keypoint_params round at the rat's current parameters over the frames the round would use
// (up to options.max_frames of them), and its gradient with respect to c_P, t_P, c_B, t_B (b̂ held fixed).
struct FitGradient {
  Eigen::VectorXd c_p, c_b;
  Eigen::MatrixXd t_p, t_b;
};
struct FitObjective {
  double silhouette = 0, consistency = 0;  // L_s (px), L_p (mm), means over the frames
  double prior = 0;                        // R (mm²) from the anchor
  double contour = 0;                      // L_c (px²), mean over the frames; 0 when w_c is 0
  double total = 0;                        // L_s + w_c L_c + w_p L_p + w_r R
};
// anchor: where R is measured from and L_c's pairs are chosen, as a round does both where it starts (nullptr: the
// rat's current parameters, so R = 0 there).
FitObjective fit_objective(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& frames,
                           const std::vector<std::vector<SilhouetteView>>& views, const FitOptions& options,
                           FitGradient* gradient, const RatParams* anchor = nullptr);

}  // namespace ratbody::model
