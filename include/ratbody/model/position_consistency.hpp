// L_p, the position-consistency loss (RatBodyFormer, appendix B): every predicted surface point keeps the
// place it has among three neighbouring points in the reference pose (the canonical surface S̃).
//
// For point j with neighbours (a, b, c) (its three nearest other points on S̃ that span a triangle), the
// reference pose gives weights w (barycentric coordinates of j's projection onto the plane of a, b, c) and a
// normal offset η, from  b̃_j = Σ_k w_k b̃_k + η m(b̃_a, b̃_b, b̃_c)  with
//   m(x_a, x_b, x_c) = n / √‖n‖,  n = (x_b − x_a) × (x_c − x_a)
// (m has the length of the triangle's size, so the relation holds for a rat of any scale). For a prediction x:
//   r_j = x_j − Σ_k w_k x_k − η_j m(x_a, x_b, x_c),       L_p = (1 / N) Σ_j ‖r_j‖   (per frame, then averaged)
#pragma once
#include <Eigen/Core>
#include <array>
#include <vector>

namespace ratbody::model {

struct PositionConsistency {
  std::vector<std::array<int, 3>> neighbours;  // (a, b, c) per point
  Eigen::MatrixXd weights;                     // N×3
  Eigen::VectorXd eta;                         // N

  // From the points' reference positions (N×3, N ≥ 4, not all on one line).
  static PositionConsistency build(const Eigen::MatrixXd& reference);

  // Mean ‖r_j‖ over the points of one frame x (N×3); when grad is given it receives ∂L/∂x (N×3, overwritten).
  // The gradient of ‖r‖ at r = 0 is taken as 0.
  double loss(const Eigen::MatrixXd& x, Eigen::MatrixXd* grad = nullptr) const;
  int size() const { return static_cast<int>(neighbours.size()); }
};

}  // namespace ratbody::model
