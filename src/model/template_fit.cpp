#include "ratbody/model/template_fit.hpp"

#include <Eigen/Dense>

#include "ratbody/error.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/umeyama.hpp"

namespace ratbody::model {

TemplateFit::TemplateFit(const CanonicalModel& cm, const TemplateFitOptions& o) : cm_(cm), o_(o) {
  const auto& V = cm.surface.V;
  for (int j = 0; j < cm.N(); ++j) {
    Eigen::Index best;
    (V.rowwise() - cm.b_tilde.row(j)).rowwise().squaredNorm().minCoeff(&best);
    nearest_vertex_.push_back(static_cast<int>(best));
  }
  vertex_places_.assign(V.rows(), {});
  std::vector<bool> seen(V.rows(), false);
  for (int f = 0; f < cm.surface.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = cm.surface.F(f, c);
      if (seen[v]) continue;
      seen[v] = true;
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      b(c) = 1;
      vertex_places_[v] = {f, b};
    }
}

Eigen::MatrixXd TemplateFit::fit(const Eigen::MatrixXd& P, const std::vector<bool>& observed,
                                 const std::vector<SilhouetteView>& views) const {
  const double s = cm_.unit_mm;
  std::vector<int> obs;
  for (int i = 0; i < cm_.K(); ++i)
    if (observed[i]) obs.push_back(i);
  if (obs.size() < 3) throw InputError("template fit: needs 3 observed keypoints, has " + std::to_string(obs.size()));
  Eigen::MatrixXd src(obs.size(), 3), dst(obs.size(), 3);
  for (size_t k = 0; k < obs.size(); ++k) src.row(k) = cm_.p_tilde.row(obs[k]) * s, dst.row(k) = P.row(obs[k]);
  const geom::Similarity sim = geom::umeyama_similarity(src, dst);
  const geom::Mesh rest{sim.apply(cm_.surface.V * s), cm_.surface.F};
  geom::ArapConstraints hard_only;
  geom::ArapFrame targets;
  targets.hard_targets = dst;
  for (int i : obs) hard_only.hard.push_back(cm_.keypoint_places[i]);
  Eigen::MatrixXd U = rest.V;
  for (int round = 0; round < o_.rounds && !views.empty(); ++round) {
    geom::ArapConstraints c = hard_only;
    Eigen::MatrixXd soft;
    std::vector<Eigen::RowVector3d> rows;
    for (Eigen::Index v = 0; v < U.rows(); v += o_.vertex_stride) {
      Eigen::Vector3d move = Eigen::Vector3d::Zero();
      int outside = 0;
      for (const auto& view : views) {
        Eigen::Vector2d uv, g;
        Eigen::Matrix<double, 2, 3> J;
        if (!view.camera.project(U.row(v).transpose(), uv, &J)) continue;
        const double D = view.sample(uv, &g);
        if (D <= 0.5 || g.norm() < 1e-9) continue;
        const Eigen::Vector2d du = -D * g.normalized();
        // The least 3D move with that image motion: J⁺ du = Jᵀ (J Jᵀ)⁻¹ du.
        move += J.transpose() * (J * J.transpose()).ldlt().solve(du);
        ++outside;
      }
      if (!outside) continue;
      c.soft.push_back(vertex_places_[v]);
      c.soft_weights.push_back(o_.soft_weight);
      rows.push_back(U.row(v) + (move / outside).transpose());
    }
    soft.resize(static_cast<Eigen::Index>(rows.size()), 3);
    for (size_t k = 0; k < rows.size(); ++k) soft.row(static_cast<Eigen::Index>(k)) = rows[k];
    targets.soft_targets = soft;
    U = geom::Arap(rest, c).solve(targets, o_.arap_iterations, U);
  }
  if (views.empty()) {
    targets.soft_targets.resize(0, 3);
    U = geom::Arap(rest, hard_only).solve(targets, o_.arap_iterations, U);
  }
  return U;
}

Eigen::MatrixXd TemplateFit::points(const Eigen::MatrixXd& fitted) const {
  Eigen::MatrixXd X(cm_.N(), 3);
  for (int j = 0; j < cm_.N(); ++j) X.row(j) = fitted.row(nearest_vertex_[j]);
  return X;
}

}  // namespace ratbody::model
