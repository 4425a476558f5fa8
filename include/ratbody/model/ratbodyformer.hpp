// RatBodyFormer (DESIGN.md; equations in docs/model.md): the canonical side, the per-rat parameters and the
// network, composed per frame:
//
//   P'  = transform(P) / c_P                        the frame's keypoints in model units, at canonical scale
//   b̂   = ARAP(S̃; p̃ ↦ P' over the observed keypoints) read at b̃   (the initial guess)
//   f_p = [P' − (p̃ + t_P), features(p̃)],  f_b = [b̂ − (b̃ + t_B), features(b̃)],  missing keypoints masked
//   δ   = Network(f_p, f_b, keep),   x = c_B (δ + b̂ + t_B)  (model units),   world = transform⁻¹(x)
// The paper writes x = c_B (δ' + b̃ + t_B); here δ' = δ + (b̂ − b̃): the network predicts the correction of the
// initial guess (a skip connection from the query), and its head starts at zero, so an untrained model is
// exactly the ARAP initial guess (docs/model.md).
#pragma once
#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ratbody/backend.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/arap_batch.hpp"
#include "ratbody/model/canonical.hpp"
#include "ratbody/model/frames.hpp"
#include "ratbody/model/pose_novelty.hpp"
#include "ratbody/model/ridge_baseline.hpp"
#include "ratbody/nn/network.hpp"

namespace ratbody::model {

struct ModelConfig {
  nn::NetworkConfig network;  // token_features is set from the encoding
  int arap_iterations = 10;   // of the initial guess
  bool rotate = true;         // turn each frame to face +x (false: the normalisation ablation, θ = 0)
};

// One frame ready for the network (model units).
struct PreparedFrame {
  std::string session, individual;
  int frame = 0;
  int rat = -1;                 // index into CanonicalModel::rats
  FrameTransform transform;
  Eigen::MatrixXd keypoints;    // P' = transform(P) / c_P  (K×3)
  std::vector<bool> observed;   // K
  Eigen::MatrixXd initial;      // b̂ (N×3), canonical scale
  Eigen::MatrixXd target;       // ground truth in model units (N×3; rows outside target_mask are 0)
  std::vector<bool> target_mask;  // N: labelled in this frame and one of this rat's points
  // With a ridge initial guess (RatBodyFormer::set_ridge): the ridge's points in world mm (N×3, NaN rows where it has
  // none); empty otherwise. refresh() puts them into `initial` for the rat's current c_B.
  Eigen::MatrixXd ridge_world;
  // The frame's pose novelty (model/pose_novelty.hpp) when the model has a novelty gate; nullopt otherwise or when
  // it cannot be judged.
  std::optional<double> novelty_mm;
  int targets() const;
};

// The novelty gate (issue 20; docs/model.md): the training poses a model keeps, and how far from them a frame may
// be before it is called novel: limit_mm, the 0.9 quantile of the validation frames' novelty against the training
// frames (or, without validation frames, of each of five contiguous folds of the training frames against the
// others). Every model trained since session 15 keeps it, and predict flags the frames beyond the limit.
// Applied (apply_novelty_gate(true), off by default), predict_world fades the network's correction of the ridge
// guess out with novelty: in full up to `full_fraction · limit_mm`, none beyond `limit_mm` (the prediction is then
// the ridge's, the model's initial guess), linearly between (no jump in time). Measured (docs/RESULTS.md, session
// 15): it helps on every paper split, where the correction is wrong beyond the validated poses, and hurts on the
// DANNCE benchmark, where it is right there; hence off by default. Without a ridge guess nothing is gated.
struct NoveltyGate {
  PoseNovelty novelty;
  double limit_mm = 0;
  double full_fraction = 0.8;
  std::string limit_from;  // "validation frames" or "training frames' folds"
  // The share of the correction applied at this novelty, in [0, 1]; 0 for a frame that cannot be judged.
  double weight(std::optional<double> novelty_mm) const;
  // From a model's training and validation frames as described above; InputError as PoseNovelty::fit, or when the
  // limit cannot be set (no frame whose novelty can be judged).
  static NoveltyGate fit(const std::vector<std::string>& keypoint_names, const std::vector<Frame>& train,
                         const std::vector<Frame>& val);
};

// Whether predict_world applies the novelty gate (set_novelty_gate). The losses and the C, T rounds see the network's
// own correction (forward), so what they fit against is ungated too.
enum class Gating { apply, off };

// How prepare solves the initial guess of a set of frames sharing their observed keypoints: by the set's size
// (16 frames or more batched on the model's backend in float, fewer by CHOLMOD in double: the fastest, but then a
// frame's guess depends on which frames are prepared with it), or always one way, so that a frame's result does
// not depend on the chunk it comes in (model::predict_sequence).
enum class InitialGuessSolver { by_frame_count, batched, cholmod };

class RatBodyFormer {
 public:
  RatBodyFormer(Backend& be, CanonicalModel canonical, const ModelConfig& config);

  CanonicalModel& canonical() { return canonical_; }
  const CanonicalModel& canonical() const { return canonical_; }
  const ModelConfig& config() const { return config_; }
  nn::Network& network() { return *network_; }
  Backend& backend() { return be_; }

  // The initial guess b̂ from a ridge regression in the body frame (issue 20) instead of ARAP: for every point the
  // ridge predicts, b̂_j = transform(ridge_j) / c_Bj, so an untrained network (head at zero) reproduces the ridge
  // and the network learns the residual over the linear model; ARAP's b̂ stays where the ridge has no prediction
  // (a frame without a body frame, a point without training frames). Kept in the checkpoint. Empty: ARAP only.
  void set_ridge(std::optional<RidgeBaseline> ridge) { ridge_ = std::move(ridge); }
  const std::optional<RidgeBaseline>& ridge() const { return ridge_; }

  void set_novelty_gate(std::optional<NoveltyGate> gate) { gate_ = std::move(gate); }
  const std::optional<NoveltyGate>& novelty_gate() const { return gate_; }
  // Whether predict_world applies the gate (not kept in the checkpoint: a choice of the caller; off by default).
  void apply_novelty_gate(bool on) { gate_applied_ = on; }
  // Whether the gate changes predictions: applied, and a ridge guess to fall back on.
  bool gates() const { return gate_applied_ && gate_.has_value() && ridge_.has_value(); }
  // Whether it could (a gate and a ridge guess), applied or not.
  bool can_gate() const { return gate_.has_value() && ridge_.has_value(); }

  void set_initial_guess_solver(InitialGuessSolver s) { initial_guess_solver_ = s; }
  InitialGuessSolver initial_guess_solver() const { return initial_guess_solver_; }

  // Model-frame inputs and ARAP initial guesses of frames whose rats the model has parameters for
  // (InputError otherwise). Frames without a heading (too few keypoints) are skipped and counted in *skipped.
  std::vector<PreparedFrame> prepare(const std::vector<Frame>& frames, int* skipped = nullptr);
  // Recomputes the keypoint inputs and initial guesses after the rats' c_P changed.
  void refresh(std::vector<PreparedFrame>& frames);

  struct Batch {
    std::vector<const PreparedFrame*> frames;
    Tensor f_p, f_b, keep, delta;
    nn::Network::Cache cache;
    std::vector<Eigen::MatrixXd> delta_host;  // per frame N×3
  };
  // Forward over a batch; returns x per frame (model units).
  std::vector<Eigen::MatrixXd> forward(Batch& batch);
  // ∂L/∂ the network's displacement inputs per frame: `keypoints` K×3, of f_p's first three columns
  // (P'/c_P − (p̃ + t_P); zero rows for keypoints not observed), `points` N×3, of f_b's (b̂ − (b̃ + t_B)).
  struct InputGradients {
    std::vector<Eigen::MatrixXd> keypoints, points;
  };
  // Gradients of the network's parameters for ∂L/∂x per frame (after forward on the same batch); with
  // `inputs`, also the gradients with respect to the network's inputs (nn::Network::backward's df_p, df_b).
  void backward(Batch& batch, const std::vector<Eigen::MatrixXd>& dx, InputGradients* inputs = nullptr);
  // Predictions in world mm for many frames, in chunks of `chunk` frames, with the novelty gate applied (gates()).
  std::vector<Eigen::MatrixXd> predict_world(const std::vector<PreparedFrame>& frames, int chunk = 64, Gating gating = Gating::apply);

 private:
  // The ARAP of one observed set: its CHOLMOD factorisation and, made when first needed, its batched solver
  // on the model's backend.
  struct ArapSolver {
    std::unique_ptr<geom::Arap> arap;
    std::unique_ptr<geom::ArapBatch> batch;
  };
  ArapSolver& arap_for(const std::vector<bool>& observed);
  // The positional features of the keypoint or point tokens (tokens × 2LE floats): encoded on the backend by the
  // positional_encoding kernel from the canonical model's φ̂, once, and again only when φ̂ changes.
  struct EncodedFeatures {
    Eigen::MatrixXd coords;  // the φ̂ they were encoded from
    std::vector<float> values;
  };
  const std::vector<float>& encoded_features(EncodedFeatures& e, const Eigen::MatrixXd& coords);
  EncodedFeatures features_p_, features_b_;
  Backend& be_;
  CanonicalModel canonical_;
  ModelConfig config_;
  std::unique_ptr<nn::Network> network_;
  std::map<std::vector<bool>, ArapSolver> arap_;  // one per observed set
  std::optional<RidgeBaseline> ridge_;
  std::optional<NoveltyGate> gate_;
  bool gate_applied_ = false;
  InitialGuessSolver initial_guess_solver_ = InitialGuessSolver::by_frame_count;
};

}  // namespace ratbody::model
