#include "ratbody/model/batch_losses.hpp"

#include <string>

#include "ratbody/error.hpp"

namespace ratbody::model {

BatchLosses::BatchLosses(Backend& be, const PositionConsistency& pc) : be_(be), n_(pc.size()) {
  std::vector<double> w(3 * size_t(n_)), eta(n_);
  for (int j = 0; j < n_; ++j) {
    for (int q = 0; q < 3; ++q) w[3 * j + q] = pc.weights(j, q);
    eta[j] = pc.eta(j);
  }
  tables_ = be.position_consistency_tensors(uint32_t(n_), pc.neighbours, w, eta);
}

BatchLossValues BatchLosses::evaluate(const std::vector<const PreparedFrame*>& frames, const std::vector<Eigen::MatrixXd>& x,
                                      double w3, double wp, std::vector<Eigen::MatrixXd>& grads) {
  const size_t B = frames.size(), N = size_t(n_);
  if (x.size() != B) throw InputError("batch losses: " + std::to_string(x.size()) + " predictions for " + std::to_string(B) + " frames");
  BatchLossValues v;
  grads.assign(B, Eigen::MatrixXd::Zero(n_, 3));
  if (B == 0) return v;
  std::vector<float> xs(B * N * 3), target(B * N * 3, 0.0f), mask(B * N, 0.0f);
  for (size_t f = 0; f < B; ++f) {
    if (x[f].rows() != n_ || x[f].cols() != 3) throw InputError("batch losses: a prediction is not " + std::to_string(n_) + "x3");
    for (size_t j = 0; j < N; ++j)
      for (int d = 0; d < 3; ++d) {
        xs[(f * N + j) * 3 + d] = float(x[f](j, d));
        if (frames[f]->target_mask[j]) target[(f * N + j) * 3 + d] = float(frames[f]->target(j, d));
      }
    for (size_t j = 0; j < N; ++j) mask[f * N + j] = frames[f]->target_mask[j] ? 1.0f : 0.0f;
  }
  const uint32_t n = uint32_t(N), count = uint32_t(B * N);
  if (frames_ != B) {
    frames_ = B;
    x_ = be_.tensor(3 * size_t(count)), target_ = be_.tensor(3 * size_t(count)), mask_ = be_.tensor(count);
    d3_ = be_.tensor(count), g3_ = be_.tensor(3 * size_t(count)), dp_ = be_.tensor(count), gp_ = be_.tensor(3 * size_t(count));
  }
  be_.write(x_, xs);
  be_.write(target_, target);
  be_.write(mask_, mask);
  be_.point_l2({count, 1.0f}, x_, target_, mask_, d3_, g3_);  // per frame scaled below by 1 / its number of targets
  be_.position_consistency({uint32_t(B), n, 1.0f / float(n)}, tables_, x_, dp_, gp_);
  const std::vector<float> h_d3 = be_.read(d3_), h_g3 = be_.read(g3_), h_dp = be_.read(dp_), h_gp = be_.read(gp_);
  for (size_t f = 0; f < B; ++f) {
    const int targets = frames[f]->targets();
    double s3 = 0, sp = 0;
    for (size_t j = 0; j < N; ++j) s3 += h_d3[f * N + j], sp += h_dp[f * N + j];
    v.l3d += targets > 0 ? s3 / targets : 0.0;
    v.lp += sp / double(N);
    const double k3 = targets > 0 ? w3 / targets : 0.0;
    for (size_t j = 0; j < N; ++j)
      for (int d = 0; d < 3; ++d)
        grads[f](j, d) = k3 * h_g3[(f * N + j) * 3 + d] + wp * h_gp[(f * N + j) * 3 + d];
  }
  return v;
}

}  // namespace ratbody::model
