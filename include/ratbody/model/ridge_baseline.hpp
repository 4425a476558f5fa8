// Ridge regression from the keypoints to the surface points in a body frame (issue 20; DESIGN.md, "What a
// trustworthy result looks like"): the strong simple baseline every accuracy table carries, and an initial guess
// the network can start from (RatBodyFormer::set_ridge).
//
// Body frame of one frame (world mm, +z up):
//     o = the tail base;  h = the nose, or where the nose is missing the mean of the observed eyes and ears;
//     x̂ = ((h − o)_x, (h − o)_y, 0) / ‖·‖   (the floor projection of tail base → nose),  ẑ = +z,  ŷ = ẑ × x̂;
//     body(x) = Rᵀ (x − o),  R = [x̂ ŷ ẑ].
// A frame without a tail base or a head point, or whose head is within 1 mm of straight above the tail base in the
// floor plane, has no body frame and is not predicted (predict returns nullopt). Rotating or moving a frame about
// +z rotates or moves its prediction with it, exactly.
//
// Features u ∈ R^{3K}: every keypoint's body coordinates, standardised per component by the training frames'
// mean and standard deviation (over the frames where that keypoint is observed); a missing keypoint's components
// are 0, its training mean. Targets: each point's body coordinates y_j ∈ R³.
//
// Per point j, over the training frames T_j in which it is labelled (its own rat's markers, as L_3D is masked):
//     W_j, c_j = argmin Σ_{t∈T_j} ‖W_j u_t + c_j − y_jt‖² + λ |T_j| ‖W_j‖²_F        (c_j not penalised)
// i.e. with u and y centred over T_j (means ū_j, ȳ_j):  W_jᵀ = (UᵀU + λ|T_j| I)⁻¹ UᵀY,  c_j = ȳ_j − W_j ū_j,
// solved through the eigendecomposition of UᵀU (Eigen's SelfAdjointEigenSolver), so every λ of the grid costs
// one matrix product. One λ for all points: the grid value with the smallest mean L2 error (mm) over the
// validation frames' labelled points; with no validation frames, over `folds` contiguous folds of the training
// frames (each fold predicted by the fit on the others). A point with no training frame is not fitted
// (has_point false) and predicted as the mean body-frame position of nothing: callers fall back for it.
//
// Everything is stored rounded to float32 (round_to_float), so a model that saves it and loads it back predicts
// the same bytes.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "ratbody/model/frames.hpp"

namespace ratbody::model {

struct BodyFrameRoles {
  int tail = -1, nose = -1;
  std::vector<int> head;  // eyes and ears (the nose's stand-ins)
  // From the standard keypoint names; InputError naming what is missing when there is no tail_base, or neither a
  // nose nor an eye or ear.
  static BodyFrameRoles from_names(const std::vector<std::string>& keypoint_names);
};

struct BodyFrame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // columns x̂, ŷ, ẑ in world
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::MatrixXd to_body(const Eigen::MatrixXd& world) const;  // k×3 → k×3
  Eigen::MatrixXd to_world(const Eigen::MatrixXd& body) const;
};

// The body frame of keypoints K×3 (world mm) with their observed flags; nullopt as described above.
std::optional<BodyFrame> body_frame(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed,
                                    const BodyFrameRoles& roles);

// One frame for fitting or scoring: keypoints and the points' truth in world mm.
struct RidgeFrame {
  Eigen::MatrixXd keypoints;  // K×3
  std::vector<bool> observed; // K
  Eigen::MatrixXd points;     // N×3 (rows outside mask are ignored)
  std::vector<bool> mask;     // N
};

// Dataset frames as ridge frames for the model's points `point_names` ("individual/marker"): point j is labelled in
// a frame exactly when the frame's rat is j's individual and the frame has that marker (L_3D's mask).
std::vector<RidgeFrame> ridge_frames(const std::vector<Frame>& frames, const std::vector<std::string>& point_names);

struct RidgeOptions {
  std::vector<double> lambdas;  // empty: 10^-6, 10^-5.5, …, 10^2 (17 values)
  int folds = 5;                // without validation frames
};

class RidgeBaseline {
 public:
  RidgeBaseline() = default;
  // Fits on `train`, λ chosen on `val` (see above). InputError when no training frame has a body frame, when
  // frames' sizes disagree with keypoint_names / each other, or when a value is not finite.
  static RidgeBaseline fit(const std::vector<std::string>& keypoint_names, const std::vector<RidgeFrame>& train,
                           const std::vector<RidgeFrame>& val, const RidgeOptions& options = {});

  // The N points in world mm; nullopt when the frame has no body frame. Rows of points without a fit are NaN.
  std::optional<Eigen::MatrixXd> predict(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed) const;

  int K() const { return static_cast<int>(mean_.size() / 3); }
  int N() const { return static_cast<int>(bias_.rows()); }
  bool empty() const { return bias_.rows() == 0; }
  bool has_point(int j) const { return fitted_[static_cast<size_t>(j)]; }
  double lambda() const { return lambda_; }
  // Mean L2 error (mm) of each λ tried on the validation frames (or the folds), in grid order.
  const std::vector<std::pair<double, double>>& lambda_curve() const { return curve_; }
  bool chosen_on_validation() const { return on_validation_; }
  double selection_error_mm() const { return selection_mm_; }  // the chosen λ's entry of lambda_curve

  // The stored form (checkpoint): mean, std (3K), weights (N × 3 × 3K, row-major: point, output axis, feature),
  // bias (N × 3), fitted (N), λ, and the keypoint names (for the roles).
  const Eigen::VectorXd& feature_mean() const { return mean_; }
  const Eigen::VectorXd& feature_std() const { return std_; }
  const std::vector<Eigen::MatrixXd>& weights() const { return weights_; }  // per point 3 × 3K
  const Eigen::MatrixXd& bias() const { return bias_; }                      // N × 3
  const std::vector<bool>& fitted() const { return fitted_; }
  const std::vector<std::string>& keypoint_names() const { return names_; }
  static RidgeBaseline from_parts(std::vector<std::string> keypoint_names, Eigen::VectorXd mean, Eigen::VectorXd std,
                                  std::vector<Eigen::MatrixXd> weights, Eigen::MatrixXd bias, std::vector<bool> fitted,
                                  double lambda);

 private:
  void round_to_float();
  Eigen::VectorXd features(const Eigen::MatrixXd& body_keypoints, const std::vector<bool>& observed) const;
  std::vector<std::string> names_;
  BodyFrameRoles roles_;
  Eigen::VectorXd mean_, std_;
  std::vector<Eigen::MatrixXd> weights_;
  Eigen::MatrixXd bias_;
  std::vector<bool> fitted_;
  double lambda_ = 0;
  std::vector<std::pair<double, double>> curve_;
  bool on_validation_ = false;
  double selection_mm_ = 0;
};

}  // namespace ratbody::model
