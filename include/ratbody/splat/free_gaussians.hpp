// Free 3D Gaussians (plain 3DGS, bound to nothing): the one-scene baseline of issue 18 / the paper's Table B.
// Gaussian i: mean μ (mm), log-scales σ, rotation quaternion q (w x y z, normalised before use), opacity logit,
// RGB colour (optionally degree-1 SH, sh1); Σ = R(q/|q|) diag(exp(2σ)) Rᵀ.
#pragma once
#include <Eigen/Core>

#include "ratbody/splat/binding.hpp"

namespace ratbody::splat {

struct FreeGaussians {
  Eigen::MatrixXd means;      // n×3
  Eigen::MatrixXd log_scale;  // n×3
  Eigen::MatrixXd rotation;   // n×4
  Eigen::VectorXd opacity;    // n, logits
  Eigen::MatrixXd colour;     // n×3 (with sh1: the DC part)
  Eigen::MatrixXd sh1;        // n×9 degree-1 SH coefficients, or empty (BoundGaussians::sh1)
  int size() const { return static_cast<int>(means.rows()); }
};

// InputError naming the field on a shape that disagrees or a value that is not finite.
void validate_free(const FreeGaussians& g);
WorldGaussians free_world(const FreeGaussians& g);
// Gradients with respect to every field (same shapes) from the gradient with respect to the world Gaussians.
FreeGaussians free_backward(const FreeGaussians& g, const WorldGradients& grad);
// The free Gaussians that are, in world space, the bound ones on mesh V (the baseline's start: the same
// Gaussians GaussianRat starts from, placed on one frame's surface and then left free).
FreeGaussians free_from_binding(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                                const Eigen::VectorXd& pose);
FreeGaussians select(const FreeGaussians& g, const std::vector<int>& keep);

}  // namespace ratbody::splat
