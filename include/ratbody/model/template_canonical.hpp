// The template fallback of the canonical surface S̃ (issue 4, item 5): a dataset without canonical.ply gets
// the shipped dm_control rat (its welded skin) in the simulator's reference pose — standing on the hind feet,
// the first full rear of a seeded behaviour sequence — fitted onto one rat's reference frame: Umeyama
// similarity from the keypoints, then ARAP with the keypoints hard and the frame's triangulated beads soft
// (geom::align_to_canonical), mapped back into the world. The result is what canonical.ply would be: mm,
// world frame, the reference-frame keypoints on it, ready for build_canonical.
#pragma once
#include <string>
#include <vector>

#include "ratbody/geom/mesh.hpp"
#include "ratbody/model/frames.hpp"

namespace ratbody::model {

// The template before it meets any data: the welded skin posed in the reference pose (mm, the simulator's
// world) and its keypoints (the simulator's names and skin vertices, as surface points).
struct RatTemplate {
  geom::Mesh surface;
  std::vector<std::string> keypoint_names;
  std::vector<geom::SurfacePoint> keypoints;
};

// Read once per process from the embedded assets/template/ (made by `ratbody simulate --template`).
const RatTemplate& rat_template();

struct TemplateCanonicalOptions {
  int rounds = 5;            // closest-point rounds of the beads (geom::AlignmentOptions::outer_iterations)
  int arap_iterations = 10;  // per round
  // The reference frame's beads (any label) as soft targets: they give S̃ the rat's body, not only its
  // keypoints. Measured (docs/model.md): the ARAP initial guess about 1.7 mm better, back to canonical.ply's;
  // the trained model within seed noise. false: keypoints only.
  bool use_markers = true;
};

struct TemplateCanonical {
  geom::Mesh surface;  // S̃: mm, world
  std::string individual, session;
  int frame = -1;                   // the reference frame it is fitted to
  int keypoints_used = 0;           // dataset keypoints that the template also has (by name)
  int markers_used = 0;             // beads of that frame used as soft targets
  double scale = 0;                 // data mm per template mm (the similarity's scale)
  double similarity_residual_mm = 0;  // mean keypoint distance after the similarity alone
};

// Fits the template to `keypoints` (K×3, world mm; names in `names`; `observed` K flags, rows not observed are
// ignored) and `markers` (M×3, may be empty). InputError, listing the template's keypoints it found, when fewer
// than 3 observed keypoints are the template's.
TemplateCanonical fit_template(const RatTemplate& t, const std::vector<std::string>& names, const Eigen::MatrixXd& keypoints,
                               const std::vector<bool>& observed, const Eigen::MatrixXd& markers,
                               const TemplateCanonicalOptions& options = {});
// The same with every keypoint observed.
TemplateCanonical fit_template(const RatTemplate& t, const std::vector<std::string>& names, const Eigen::MatrixXd& keypoints,
                               const Eigen::MatrixXd& markers, const TemplateCanonicalOptions& options = {});

// S̃ for a dataset without canonical.ply, fitted to the reference frame (individuals.csv) of the first of
// `rats` — then of any individual — whose reference frame has every keypoint observed; where none has (a
// keypoint the skeleton shows only in some frames), the first whose reference frame has at least 3 of the
// template's keypoints, fitted to those (build_canonical then places the keypoints that frame lacks from other
// frames). InputError naming individuals.csv and, per individual, the template keypoints its reference frame has,
// when none has 3.
TemplateCanonical template_canonical(const data::Dataset& d, const std::vector<Frame>& frames, const std::vector<std::string>& rats,
                                     const TemplateCanonicalOptions& options = {});

}  // namespace ratbody::model
