// A template-fit baseline in the manner of MAMMAL (An et al. 2023): the rat template aligned to a frame's
// keypoints by a similarity transform, then fitted by ARAP with the keypoints hard and silhouette-derived
// points soft; markers are read off the template vertices nearest their canonical places.
//
// The template is S̃ (in mm). Per frame: T₀ = Umeyama(p̃ → P) applied to S̃ (the ARAP rest shape); then `rounds`
// times: every `vertex_stride`-th vertex that projects outside a view's mask gets the smallest 3D move that
// brings its projection onto the mask's nearest pixel (Δx = J⁺ Δu, J the projection's Jacobian, Δu = −D ∇D/‖∇D‖
// from the distance transform), averaged over the views where it is outside; these moved positions are soft
// targets (weight `soft_weight`), the observed keypoints hard, and ARAP (warm-started) deforms T₀.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/model/canonical.hpp"
#include "ratbody/model/silhouette_loss.hpp"

namespace ratbody::model {

struct TemplateFitOptions {
  int rounds = 3;
  int arap_iterations = 10;
  int vertex_stride = 8;
  double soft_weight = 1.0;
};

class TemplateFit {
 public:
  explicit TemplateFit(const CanonicalModel& cm, const TemplateFitOptions& options = {});
  // The fitted template (world mm) for one frame: keypoints K×3 world mm with observed flags (≥ 3), views
  // possibly empty (then only the similarity and the keypoints shape it).
  Eigen::MatrixXd fit(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed,
                      const std::vector<SilhouetteView>& views) const;
  // The N model points read off a fitted template: the vertex nearest each b̃_j on S̃.
  Eigen::MatrixXd points(const Eigen::MatrixXd& fitted) const;

 private:
  const CanonicalModel& cm_;
  TemplateFitOptions o_;
  std::vector<int> nearest_vertex_;                  // per model point
  std::vector<geom::SurfacePoint> vertex_places_;    // each vertex as a surface point (a face corner)
};

}  // namespace ratbody::model
