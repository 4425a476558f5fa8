#include "ratbody/model/fit_rat.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "ratbody/geom/mesh.hpp"
#include "ratbody/model/contour_loss.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/silhouette_batch.hpp"

namespace ratbody::model {

FitSet load_fit_set(const std::vector<PreparedFrame>& frames, int rat, int max_frames, const std::string& dir,
                    const data::Calibration& calibration) {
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

namespace {

// The frames of `rat` with views, at most max_frames of them, evenly spaced.
void select_frames(int rat, const std::vector<const PreparedFrame*>& all_frames,
                   const std::vector<std::vector<SilhouetteView>>& all_views, int max_frames,
                   std::vector<const PreparedFrame*>& frames, std::vector<const std::vector<SilhouetteView>*>& views) {
  for (size_t i = 0; i < all_frames.size(); ++i)
    if (!all_views[i].empty() && all_frames[i]->rat == rat) frames.push_back(all_frames[i]), views.push_back(&all_views[i]);
  if (frames.size() > size_t(max_frames)) {  // evenly spaced subset
    std::vector<const PreparedFrame*> f2;
    std::vector<const std::vector<SilhouetteView>*> v2;
    for (int k = 0; k < max_frames; ++k) {
      const size_t i = k * frames.size() / max_frames;
      f2.push_back(frames[i]), v2.push_back(views[i]);
    }
    frames.swap(f2), views.swap(v2);
  }
}

// ∂L/∂x in model units from ∂L/∂world: world = R_z(θ) (x − q) s + o  ⇒  ∂L/∂x = s ∂L/∂world R_z(θ).
Eigen::MatrixXd to_model_gradient(const FrameTransform& T, const Eigen::MatrixXd& g_world) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(T.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return g_world * R * T.scale;
}

// Frames per network pass of a round (bounds the attention's memory).
constexpr size_t kChunk = 32;

// The prior R (mm²) of `rp` against `anchor`, and w_r times its gradient added to g (when given). With
// keypoint_params false, C_P and T_P do not move and are left out.
double prior(const CanonicalModel& cm, const RatParams& rp, const RatParams& anchor, bool keypoint_params, double w,
             FitGradient* g) {
  const double s2 = cm.unit_mm * cm.unit_mm;
  const double N = double(cm.N()), K = double(cm.K());
  const Eigen::VectorXd dcb = rp.c_b - anchor.c_b;
  const Eigen::MatrixXd dtb = rp.t_b - anchor.t_b;
  double r = s2 * (dcb.squaredNorm() + dtb.squaredNorm()) / N;
  if (g) g->c_b += (2 * w * s2 / N) * dcb, g->t_b += (2 * w * s2 / N) * dtb;
  if (keypoint_params) {
    const Eigen::VectorXd dcp = rp.c_p - anchor.c_p;
    const Eigen::MatrixXd dtp = rp.t_p - anchor.t_p;
    r += s2 * (dcp.squaredNorm() + dtp.squaredNorm()) / K;
    if (g) g->c_p += (2 * w * s2 / K) * dcp, g->t_p += (2 * w * s2 / K) * dtp;
  }
  return r;
}

// L_c's data for a round: per frame, its views' inside distances and its pairs G, chosen from the prediction where
// the round starts, with the normals of S̃ fitted to it (dense_surface.hpp) at the points' faces.
struct ContourSet {
  std::vector<std::vector<InsideDistance>> inside;
  std::vector<std::vector<ContourPair>> pairs;
};

ContourSet contour_set(RatBodyFormer& model, const std::vector<const PreparedFrame*>& frames,
                       const std::vector<const std::vector<SilhouetteView>*>& views, const FitOptions& o) {
  const CanonicalModel& cm = model.canonical();
  std::vector<PreparedFrame> copies;
  for (const auto* f : frames) copies.push_back(*f);
  const auto world = model.predict_world(copies, 64, Gating::off);  // the network's own correction, as the losses see it
  const auto surfaces = dense_surfaces(cm, copies, world);
  ContourSet c;
  for (size_t k = 0; k < frames.size(); ++k) {
    Eigen::MatrixXd normals(cm.N(), 3);
    for (int j = 0; j < cm.N(); ++j) {
      const Eigen::Vector3i f = cm.surface.F.row(cm.point_places[j].face);
      const Eigen::Vector3d a = surfaces[k].row(f(0)), b = surfaces[k].row(f(1)), d = surfaces[k].row(f(2));
      normals.row(j) = (b - a).cross(d - a).normalized().transpose();
    }
    std::vector<InsideDistance> inside;
    for (const auto& v : *views[k]) inside.push_back(InsideDistance::from_view(v));
    c.inside.push_back(std::move(inside));
    auto pairs = contour_pairs(*views[k], world[k], normals, o.contour_max_cos);
    if (!o.points.empty()) {  // only the measured points' pairs
      std::vector<bool> measured(cm.N(), false);
      for (int j : o.points) measured[j] = true;
      std::erase_if(pairs, [&](const ContourPair& q) { return !measured[q.point]; });
    }
    c.pairs.push_back(std::move(pairs));
  }
  return c;
}

// The keypoint_params objective and gradient over selected frames (the network run forward, and backward
// with its input gradients, and L_s (silhouettes: the frames' views) on the model's backend; everything else on
// the host in double).
FitObjective objective(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& frames,
                       SilhouetteBatch& silhouettes, const std::vector<const std::vector<SilhouetteView>*>& views,
                       const ContourSet* contour, const FitOptions& o, const RatParams& anchor, FitGradient* g) {
  const double weight_p = o.weight_p;
  CanonicalModel& cm = model.canonical();
  const RatParams& rp = cm.rats[rat];
  const int N = cm.N(), K = cm.K();
  if (g) {
    g->c_p.setZero(K), g->t_p.setZero(K, 3), g->c_b.setZero(N), g->t_b.setZero(N, 3);
  }
  FitObjective out;
  const double F = double(frames.size());
  for (size_t i = 0; i < frames.size(); i += kChunk) {
    RatBodyFormer::Batch b;
    for (size_t k = i; k < std::min(frames.size(), i + kChunk); ++k) b.frames.push_back(frames[k]);
    const auto x = model.forward(b);
    std::vector<Eigen::MatrixXd> dx(x.size()), world(x.size());
    for (size_t k = 0; k < x.size(); ++k) world[k] = b.frames[k]->transform.to_world(x[k]);
    SilhouetteBatchResult ls;
    if (o.points.empty()) {
      ls = silhouettes.evaluate(world, int(i));
    } else {  // L_s on the measured points only; their gradient scattered back into N rows
      std::vector<Eigen::MatrixXd> measured(world.size(), Eigen::MatrixXd(o.points.size(), 3));
      for (size_t k = 0; k < world.size(); ++k)
        for (size_t q = 0; q < o.points.size(); ++q) measured[k].row(q) = world[k].row(o.points[q]);
      ls = silhouettes.evaluate(measured, int(i));
      for (auto& gk : ls.grad) {
        Eigen::MatrixXd all = Eigen::MatrixXd::Zero(N, 3);
        for (size_t q = 0; q < o.points.size(); ++q) all.row(o.points[q]) = gk.row(q);
        gk = std::move(all);
      }
    }
    for (size_t k = 0; k < x.size(); ++k) {
      const PreparedFrame& p = *b.frames[k];
      Eigen::MatrixXd g_p, g_c;
      Eigen::MatrixXd g_world = ls.grad[k];
      out.silhouette += ls.loss[k] / F;
      if (contour) {
        const size_t f = i + k;
        out.contour += contour_loss(*views[f], contour->inside[f], contour->pairs[f], world[k], o.contour_tau, g ? &g_c : nullptr) / F;
        if (g) g_world += o.weight_contour * g_c;
      }
      out.consistency += cm.consistency.loss(x[k], g ? &g_p : nullptr) * cm.unit_mm / F;
      if (!g) continue;
      dx[k] = (to_model_gradient(p.transform, g_world) + weight_p * cm.unit_mm * g_p) / F;
      // x = c_B ⊙ u, u = δ + b̂ + t_B: the direct paths to c_B and t_B.
      const Eigen::MatrixXd u = b.delta_host[k] + p.initial + rp.t_b;
      g->c_b += (dx[k].array() * u.array()).rowwise().sum().matrix();
      g->t_b += (dx[k].array().colwise() * rp.c_b.array()).matrix();
    }
    if (!g) continue;
    RatBodyFormer::InputGradients in;
    model.backward(b, dx, &in);
    for (size_t k = 0; k < x.size(); ++k) {
      const PreparedFrame& p = *b.frames[k];
      // f_b = b̂ − (b̃ + t_B);  f_p = P'/c_P − (p̃ + t_P) for the observed keypoints (others are 0 rows).
      g->t_b -= in.points[k];
      g->t_p -= in.keypoints[k];
      for (int j = 0; j < K; ++j)
        if (p.observed[j]) g->c_p(j) -= in.keypoints[k].row(j).dot(p.keypoints.row(j)) / (rp.c_p(j) * rp.c_p(j));
    }
  }
  out.prior = prior(cm, rp, anchor, true, o.weight_prior, g);
  out.total = out.silhouette + o.weight_contour * out.contour + weight_p * out.consistency + o.weight_prior * out.prior;
  return out;
}

// One Adam update of `x` in double.
template <class M>
void adam(M& x, M& m, M& v, const M& g, double lr, int step) {
  const double b1 = 0.9, b2 = 0.999, eps = 1e-12;
  m = b1 * m + (1 - b1) * g;
  v = b2 * v + (1 - b2) * g.cwiseAbs2();
  const double c1 = 1 - std::pow(b1, step), c2 = 1 - std::pow(b2, step);
  x -= (lr * (m / c1).array() / ((v / c2).array().sqrt() + eps)).matrix();
}

template <class M>
void round_to_float(M& x) {
  x = x.template cast<float>().template cast<double>();
}

void check_points(const FitOptions& o, int N) {
  if (o.points.empty()) return;
  if (!o.keypoint_params) throw std::invalid_argument("fit_rat: FitOptions::points needs the keypoint_params form");
  std::vector<bool> seen(N, false);
  for (int j : o.points) {
    if (j < 0 || j >= N || seen[j]) throw std::invalid_argument("fit_rat: FitOptions::points: " + std::to_string(j) +
                                                                " is not a point or is named twice");
    seen[j] = true;
  }
}

}  // namespace

FitObjective fit_objective(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& all_frames,
                           const std::vector<std::vector<SilhouetteView>>& all_views, const FitOptions& o,
                           FitGradient* gradient, const RatParams* anchor) {
  check_points(o, model.canonical().N());
  std::vector<const PreparedFrame*> frames;
  std::vector<const std::vector<SilhouetteView>*> views;
  select_frames(rat, all_frames, all_views, o.max_frames, frames, views);
  if (frames.empty()) return {};
  SilhouetteBatch silhouettes(model.backend(), views);
  RatParams& rp = model.canonical().rats[rat];
  const RatParams here = rp;
  ContourSet contour;
  if (o.weight_contour > 0) {  // L_c's pairs, chosen at the anchor as a round chooses them where it starts
    if (anchor) rp = *anchor;
    contour = contour_set(model, frames, views, o);
    rp = here;
  }
  return objective(model, rat, frames, silhouettes, views, o.weight_contour > 0 ? &contour : nullptr, o, anchor ? *anchor : here,
                   gradient);
}

FitReport fit_rat_params(RatBodyFormer& model, int rat, const std::vector<const PreparedFrame*>& all_frames,
                         const std::vector<std::vector<SilhouetteView>>& all_views, const FitOptions& o) {
  check_points(o, model.canonical().N());
  FitReport rep;
  std::vector<const PreparedFrame*> frames;
  std::vector<const std::vector<SilhouetteView>*> views;
  select_frames(rat, all_frames, all_views, o.max_frames, frames, views);
  rep.frames = static_cast<int>(frames.size());
  if (frames.empty()) return rep;
  SilhouetteBatch silhouettes(model.backend(), views);  // the distance transforms go up once per round

  CanonicalModel& cm = model.canonical();
  RatParams& rp = cm.rats[rat];
  const RatParams anchor = rp;  // R is measured from here
  const int N = cm.N();
  if (o.keypoint_params) {
    const ContourSet contour_data = o.weight_contour > 0 ? contour_set(model, frames, views, o) : ContourSet{};
    const ContourSet* contour = o.weight_contour > 0 ? &contour_data : nullptr;
    FitObjective before = objective(model, rat, frames, silhouettes, views, contour, o, anchor, nullptr);
    rep.silhouette_before = before.silhouette, rep.consistency_before = before.consistency, rep.contour_before = before.contour;
    FitGradient g, m, v;
    for (auto* t : {&m, &v})
      t->c_p.setZero(cm.K()), t->t_p.setZero(cm.K(), 3), t->c_b.setZero(N), t->t_b.setZero(N, 3);
    for (int step = 1; step <= o.steps; ++step) {
      objective(model, rat, frames, silhouettes, views, contour, o, anchor, &g);
      adam(rp.c_p, m.c_p, v.c_p, g.c_p, o.lr, step);
      adam(rp.t_p, m.t_p, v.t_p, g.t_p, o.lr, step);
      adam(rp.c_b, m.c_b, v.c_b, g.c_b, o.lr, step);
      adam(rp.t_b, m.t_b, v.t_b, g.t_b, o.lr, step);
    }
    round_to_float(rp.c_p), round_to_float(rp.t_p), round_to_float(rp.c_b), round_to_float(rp.t_b);
    const FitObjective after = objective(model, rat, frames, silhouettes, views, contour, o, anchor, nullptr);
    rep.silhouette_after = after.silhouette, rep.consistency_after = after.consistency, rep.prior_after = after.prior;
    rep.contour_after = after.contour;
    return rep;
  }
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
    std::vector<Eigen::MatrixXd> xs(frames.size()), world(frames.size());
    for (size_t f = 0; f < frames.size(); ++f) {
      xs[f] = (delta[f] + frames[f]->initial + rp.t_b).array().colwise() * rp.c_b.array();  // x = c ⊙ u
      world[f] = frames[f]->transform.to_world(xs[f]);
    }
    const SilhouetteBatchResult ls_all = silhouettes.evaluate(world);
    for (size_t f = 0; f < frames.size(); ++f) {
      const FrameTransform& T = frames[f]->transform;
      const Eigen::MatrixXd u = delta[f] + frames[f]->initial + rp.t_b;
      const Eigen::MatrixXd& x = xs[f];
      Eigen::MatrixXd g_p;
      const Eigen::MatrixXd& g_world = ls_all.grad[f];
      sum_s += ls_all.loss[f];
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
    if (gc) {  // the prior's gradient (C_P, T_P do not move in this form)
      FitGradient pg;
      pg.c_b = Eigen::VectorXd::Zero(N), pg.t_b = Eigen::MatrixXd::Zero(N, 3);
      prior(cm, rp, anchor, false, o.weight_prior, &pg);
      *gc += pg.c_b, *gt += pg.t_b;
    }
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
  rep.prior_after = prior(cm, rp, anchor, false, o.weight_prior, nullptr);
  return rep;
}

}  // namespace ratbody::model
