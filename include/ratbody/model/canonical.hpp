// The canonical side of RatBodyFormer (DESIGN.md): S̃ in model units, the places p̃ of the keypoints and b̃ of
// every rat's markers on it (the union of all rats' markers is what the model predicts), their positional
// features, and the per-rat parameters C_P, T_P, C_B, T_B.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ratbody/geom/mesh.hpp"
#include "ratbody/model/frames.hpp"
#include "ratbody/model/normalisation.hpp"
#include "ratbody/model/position_consistency.hpp"
#include "ratbody/model/positional_encoding.hpp"

namespace ratbody::model {

// Per-rat scale and translation (model units). A surface point is c_bj (δ_j + b̂_j + t_bj); a keypoint enters
// the encoder as p_i / c_pi − (p̃_i + t_pi).
struct RatParams {
  std::string individual;
  Eigen::VectorXd c_p;  // K
  Eigen::MatrixXd t_p;  // K×3
  Eigen::VectorXd c_b;  // N
  Eigen::MatrixXd t_b;  // N×3
  // The rat's size as keypoint_length_params reads it off its keypoints (0: not known, as in checkpoints from
  // before it was kept): what a new rat's C is scaled from (new_rat_params).
  double size = 0;
  static RatParams uniform(const std::string& individual, int K, int N, double scale);
};

struct CanonicalModel {
  std::vector<std::string> keypoint_names;  // K
  std::vector<std::string> point_names;     // N: "individual/marker"
  geom::Mesh surface;                       // S̃, model units
  double unit_mm = 1;                       // s: mm per model unit
  std::vector<geom::SurfacePoint> keypoint_places, point_places;
  Eigen::MatrixXd p_tilde, b_tilde;         // K×3, N×3 (model units)
  PositionalEncodingConfig encoding;
  Eigen::MatrixXd features_p, features_b;   // K×F, N×F
  Eigen::MatrixXd coords_p, coords_b;       // K×E, N×E: φ̂, which the model encodes on its backend
  PositionConsistency consistency;          // L_p on the N points
  HeadingRoles roles;
  std::vector<RatParams> rats;              // the rats the model has met (training, test-time optimisation)

  int K() const { return static_cast<int>(keypoint_names.size()); }
  int N() const { return static_cast<int>(point_names.size()); }
  // Index of a rat's parameters; -1 when the model has not met it.
  int rat_index(const std::string& individual) const;
  // C from the ratio of the frames' head keypoints' spread (all keypoints' where a frame has fewer than two of the
  // head's) to the canonical ones', the median over frames; T = 0. A rat's size (RatParams::size), and what
  // new_rat_params scales the met rats' C by.
  RatParams keypoint_length_params(const std::string& individual, const std::vector<Frame>& frames) const;
  // One frame's part of it: the ratio keypoint_length_params takes the median of, or NaN where the frame does not
  // count (another individual, fewer than 3 observed keypoints, a zero spread). For a session read a chunk at a time
  // (model/predict_sequence.hpp); keypoint_length_size gives the median of the ratios, as keypoint_length_params does.
  double keypoint_length_ratio(const std::string& individual, const Frame& frame) const;
  double keypoint_length_size(const std::string& individual, std::vector<double> ratios) const;
  // The start for a rat the model has not met (eval, predict), from the met rats (`met`: the checkpoint's rats):
  // T their mean (T is in S̃'s units: it does not depend on size), and C their mean C relative to their size,
  // times this rat's size (keypoint_length_params), per keypoint and per point. Where a met rat's size is not
  // known, C is the size alone; with no rat met, this is keypoint_length_params. Why not C = size, T = 0: the
  // training rounds move every rat's C and T alike (the network takes C_P, T_P in its inputs and follows them):
  // T_P by 14-17 mm per keypoint after 15 epochs and 34-42 mm after 40 on the paper preset, so T = 0 gives a new
  // rat inputs the network never saw.
  RatParams new_rat_params(const std::string& individual, const std::vector<Frame>& frames,
                           const std::vector<RatParams>& met) const;
  // The same for a rat whose size is known (positive and finite, else std::invalid_argument): what training's
  // new-rat practice gives a met rat (TrainOptions::new_rat_practice).
  RatParams new_rat_params(const std::string& individual, double size, const std::vector<RatParams>& met) const;
  // Which of the N points belong to `individual` (its own markers): the mask of L_3D.
  std::vector<bool> points_of(const std::string& individual) const;
  // Recomputes features, consistency and roles from surface, places and encoding (after loading).
  void derive();
};

struct CanonicalOptions {
  PositionalEncodingConfig encoding;
  int align_iterations = 5;  // closest-point rounds of the alignment of each rat (geom::AlignmentOptions)
  int max_extra_alignments = 8;  // frames aligned besides the reference frame to place markers it misses
};

// Builds the model's canonical side from a dataset: S̃ = canonical_mesh (mm, world: a rat's reference-frame
// surface, as `ratbody simulate` writes canonical.ply, or the rat template fitted to a reference frame:
// template_canonical.hpp), p̃ = the closest points of S̃ to the keypoints of the individual whose reference
// frame lies on it, then every individual with labelled markers among `rats` aligned to S̃
// (geom::align_to_canonical) from the labelled frame nearest to its reference frame, giving b̃ and
// C_P = C_B = 1 / (alignment scale); markers not triangulated in that frame are placed from the nearest labelled
// frames that have them (each aligned the same way). InputError naming what is missing (no rat with markers, no labelled frame
// near a reference frame, S̃ not matching any rat's reference keypoints).
CanonicalModel build_canonical(const data::Dataset& d, const std::vector<Frame>& frames, const geom::Mesh& canonical_mesh,
                               const std::vector<std::string>& rats, const CanonicalOptions& options = {});

}  // namespace ratbody::model
