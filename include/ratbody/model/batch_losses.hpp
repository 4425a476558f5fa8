// The training losses of a batch of frames on the model's backend: L_3D by the point_l2 kernel on each
// frame's markers, L_p by the position_consistency kernels (formulas: losses.hpp, position_consistency.hpp;
// the host functions there are their per-frame definitions and what the tests compare against).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/backend.hpp"
#include "ratbody/model/position_consistency.hpp"
#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

struct BatchLossValues {
  double l3d = 0, lp = 0;  // sums over the batch's frames of the per-frame losses
};

class BatchLosses {
 public:
  // The L_p tables are uploaded once.
  BatchLosses(Backend& be, const PositionConsistency& consistency);
  // For predictions x (one N×3 per frame): the sums over frames of L_3D and L_p, and in grads (resized, one
  // N×3 per frame) ∂(w3 Σ L_3D + wp Σ L_p)/∂x.
  BatchLossValues evaluate(const std::vector<const PreparedFrame*>& frames, const std::vector<Eigen::MatrixXd>& x,
                           double w3, double wp, std::vector<Eigen::MatrixXd>& grads);

 private:
  Backend& be_;
  int n_ = 0;
  PositionConsistencyTensors tables_;
  // Work tensors of the last batch size, reused while it stays (every step of an epoch but the last).
  size_t frames_ = 0;
  Tensor x_, target_, mask_, d3_, g3_, dp_, gp_;
};

}  // namespace ratbody::model
