#include "ratbody/model/fit_rat.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <set>

namespace ratbody::model {

FitSet load_fit_set(const std::vector<PreparedFrame>& frames, int rat, int max_frames, const std::string& dir,
                    const sim::Calibration& calibration) {
  std::vector<const PreparedFrame*> unique;
  std::set<std::pair<std::string, int>> seen;
  for (const auto& f : frames)
    if (f.rat == rat && seen.insert({f.session, f.frame}).second) unique.push_back(&f);
  FitSet set;
  const size_t step = std::max<size_t>(1, unique.size() / std::max(1, max_frames));
  for (size_t i = 0; i < unique.size() && set.frames.size() < size_t(max_frames); i += step) {
    auto v = frame_silhouettes(dir, calibration, unique[i]->session, unique[i]->frame);
    if (!v.empty()) set.frames.push_back(unique[i]), set.views.push_back(std::move(v));
  }
  return set;
}

FitReport fit_rat_params(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& all_frames,
                         const std::vector<std::vector<SilhouetteView>>& all_views, const FitOptions& o) {
  FitReport rep;
  std::vector<const PreparedFrame*> frames;
  std::vector<const std::vector<SilhouetteView>*> views;
  for (size_t i = 0; i < all_frames.size(); ++i)
    if (!all_views[i].empty() && all_frames[i]->rat == rat) frames.push_back(all_frames[i]), views.push_back(&all_views[i]);
  if (frames.size() > size_t(o.max_frames)) {  // evenly spaced subset
    std::vector<const PreparedFrame*> f2;
    std::vector<const std::vector<SilhouetteView>*> v2;
    for (int k = 0; k < o.max_frames; ++k) {
      const size_t i = k * frames.size() / o.max_frames;
      f2.push_back(frames[i]), v2.push_back(views[i]);
    }
    frames.swap(f2), views.swap(v2);
  }
  rep.frames = static_cast<int>(frames.size());
  if (frames.empty()) return rep;

  CanonicalModel& cm = model.canonical();
  RatParams& rp = cm.rats[rat];
  const int N = cm.N();
  // δ per frame, held fixed through the round.
  std::vector<Eigen::MatrixXd> delta;
  for (size_t i = 0; i < frames.size(); i += 32) {
    RatBodyFormer::Batch b;
    for (size_t k = i; k < std::min(frames.size(), i + 32); ++k) b.frames.push_back(frames[k]);
    model.forward(b);
    for (auto& d : b.delta_host) delta.push_back(d);
  }
  // Loss and gradient over the frames for the current c_b, t_b.
  auto evaluate = [&](Eigen::VectorXd* gc, Eigen::MatrixXd* gt, double* ls, double* lp) {
    if (gc) gc->setZero(N);
    if (gt) gt->setZero(N, 3);
    double sum_s = 0, sum_p = 0;
    const double F = double(frames.size());
    for (size_t f = 0; f < frames.size(); ++f) {
      const FrameTransform& T = frames[f]->transform;
      const Eigen::MatrixXd u = delta[f] + frames[f]->initial + rp.t_b;  // x = c ⊙ u
      const Eigen::MatrixXd x = u.array().colwise() * rp.c_b.array();
      Eigen::MatrixXd g_world, g_p;
      sum_s += silhouette_loss(*views[f], T.to_world(x), gc ? &g_world : nullptr);
      sum_p += cm.consistency.loss(x, gc ? &g_p : nullptr) * cm.unit_mm;
      if (!gc) continue;
      // world = R_z(θ) (x − q) s + o  ⇒  ∂L/∂x = s ∂L/∂world R_z(θ)
      const Eigen::Matrix3d R = Eigen::AngleAxisd(T.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::MatrixXd gx = (g_world * R * T.scale + o.weight_p * cm.unit_mm * g_p) / F;
      *gc += (gx.array() * u.array()).rowwise().sum().matrix();
      *gt += (gx.array().colwise() * rp.c_b.array()).matrix();
    }
    *ls = sum_s / F;
    *lp = sum_p / F;
  };
  evaluate(nullptr, nullptr, &rep.silhouette_before, &rep.consistency_before);
  Eigen::VectorXd mc = Eigen::VectorXd::Zero(N), vc = mc, gc;
  Eigen::MatrixXd mt = Eigen::MatrixXd::Zero(N, 3), vt = mt, gt;
  const double b1 = 0.9, b2 = 0.999, eps = 1e-12;
  for (int step = 1; step <= o.steps; ++step) {
    double ls, lp;
    evaluate(&gc, &gt, &ls, &lp);
    mc = b1 * mc + (1 - b1) * gc;
    vc = b2 * vc + (1 - b2) * gc.cwiseAbs2();
    mt = b1 * mt + (1 - b1) * gt;
    vt = b2 * vt + (1 - b2) * gt.cwiseAbs2();
    const double c1 = 1 - std::pow(b1, step), c2 = 1 - std::pow(b2, step);
    rp.c_b -= (o.lr * (mc / c1).array() / ((vc / c2).array().sqrt() + eps)).matrix();
    rp.t_b -= (o.lr * (mt / c1).array() / ((vt / c2).array().sqrt() + eps)).matrix();
  }
  // float-exact, so a checkpoint (F32) restores the same parameters.
  rp.c_b = rp.c_b.cast<float>().cast<double>();
  rp.t_b = rp.t_b.cast<float>().cast<double>();
  evaluate(nullptr, nullptr, &rep.silhouette_after, &rep.consistency_after);
  return rep;
}

}  // namespace ratbody::model
