// L_c, the contour term of a C, T round (model/fit_rat.hpp). L_s only pulls points that fall outside a mask back
// in, so a round can shrink a rat into its masks at no cost (on the paper preset's unseen 14 week rat the round
// left its prediction 10 % too narrow and too low). A point on the body's occluding contour in a view, where the
// surface is seen edge-on, must project onto the mask's boundary: from inside as from outside.
//
//   L_c = (1 / |G|) Σ_{(j, v) ∈ G} min(d_v(π_v(x_j)), τ)²,   d_v(u) = max(D_v(u) + I_v(u) − 1, 0)
//
// D_v is L_s's distance to the mask (pixels, 0 on it), I_v the distance from a mask pixel to the nearest pixel off
// it (0 off it): d_v is the distance to the mask's boundary, 0 on the pixels either side of it. G, the (point,
// view) pairs seen edge-on (|n̂ · r̂| below a bound, n the surface normal, r the ray from the camera), is chosen
// once, where the round starts. Beyond τ a pair pulls no more: a point that far inside was hidden behind another
// part of the body, or sits by a leg or the tail, which the masks hold and the points do not.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/model/silhouette_loss.hpp"

namespace ratbody::model {

// I of one view, on the mask's bounding box grown by one pixel (0 elsewhere): far smaller than the image.
struct InsideDistance {
  int x0 = 0, y0 = 0, width = 0, height = 0;
  std::vector<float> values;  // row-major height × width
  // From the view's D (the mask is where D is 0).
  static InsideDistance from_view(const SilhouetteView& view);
  // I at (u, v), bilinear, and its gradient; 0 off the box.
  double sample(const Eigen::Vector2d& uv, Eigen::Vector2d* grad = nullptr) const;
};

struct ContourPair {
  int point = 0, view = 0;
};

// The pairs of G for points X (N×3, world mm) with unit normals (N×3): in front of the camera, |n̂ · r̂| < max_cos.
std::vector<ContourPair> contour_pairs(const std::vector<SilhouetteView>& views, const Eigen::MatrixXd& X,
                                       const Eigen::MatrixXd& normals, double max_cos);

// L_c of one frame over `pairs` (px²), with ∂L_c/∂X (N×3) in grad when given. 0 when no pair is in front of its
// camera.
double contour_loss(const std::vector<SilhouetteView>& views, const std::vector<InsideDistance>& inside,
                    const std::vector<ContourPair>& pairs, const Eigen::MatrixXd& X, double tau,
                    Eigen::MatrixXd* grad = nullptr);

}  // namespace ratbody::model
