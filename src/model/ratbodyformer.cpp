#include "ratbody/model/ratbodyformer.hpp"

#include <algorithm>

#include "ratbody/error.hpp"

namespace ratbody::model {

int PreparedFrame::targets() const {
  int n = 0;
  for (bool b : target_mask) n += b;
  return n;
}

RatBodyFormer::RatBodyFormer(Backend& be, CanonicalModel canonical, const ModelConfig& config)
    : be_(be), canonical_(std::move(canonical)), config_(config) {
  config_.network.token_features = 3 + static_cast<uint32_t>(canonical_.encoding.features());
  network_ = std::make_unique<nn::Network>(be_, config_.network);
  // The output is a correction of the initial guess (x = c_B (δ + b̂ + t_B)): a zero head makes an untrained
  // network reproduce the ARAP initial guess exactly, and training starts from there.
  for (auto& p : network_->parameters())
    if (p.name == "head.weight" || p.name == "head.bias") be_.fill(*p.value, 0.0f);
}

RatBodyFormer::ArapSolver& RatBodyFormer::arap_for(const std::vector<bool>& observed) {
  auto it = arap_.find(observed);
  if (it != arap_.end()) return it->second;
  geom::ArapConstraints c;
  for (int i = 0; i < canonical_.K(); ++i)
    if (observed[i]) c.hard.push_back(canonical_.keypoint_places[i]);
  ArapSolver s;
  s.arap = std::make_unique<geom::Arap>(canonical_.surface, c);
  return arap_.emplace(observed, std::move(s)).first->second;
}

std::vector<PreparedFrame> RatBodyFormer::prepare(const std::vector<Frame>& frames, int* skipped) {
  const CanonicalModel& cm = canonical_;
  std::vector<PreparedFrame> out;
  int skip = 0;
  for (const auto& f : frames) {
    const int rat = cm.rat_index(f.individual);
    if (rat < 0) throw InputError("model: no parameters for individual " + f.individual + " (not trained on, not fitted)");
    // ARAP needs three constraints that are not collinear to fix the pose; fewer keypoints cannot be placed.
    auto t = f.observed_count() >= 3 ? frame_transform(f.keypoints, f.observed, cm.roles, cm.p_tilde, cm.unit_mm) : std::nullopt;
    if (!t) {
      ++skip;
      continue;
    }
    if (!config_.rotate) t->theta = 0;
    PreparedFrame p;
    p.session = f.session, p.individual = f.individual, p.frame = f.frame, p.rat = rat;
    p.transform = *t;
    p.observed = f.observed;
    p.keypoints = t->to_model(f.keypoints);
    for (int i = 0; i < cm.K(); ++i) p.keypoints.row(i) = p.observed[i] ? Eigen::RowVector3d(p.keypoints.row(i)) : Eigen::RowVector3d::Zero();
    p.target = Eigen::MatrixXd::Zero(cm.N(), 3);
    p.target_mask.assign(cm.N(), false);
    const std::string prefix = f.individual + "/";
    for (int j = 0; j < cm.N(); ++j) {
      const std::string& name = cm.point_names[j];
      if (name.rfind(prefix, 0) != 0) continue;
      auto it = f.markers.find(name.substr(prefix.size()));
      if (it == f.markers.end()) continue;
      p.target.row(j) = t->to_model(it->second.transpose());
      p.target_mask[j] = true;
    }
    if (ridge_)
      if (auto r = ridge_->predict(f.keypoints, f.observed)) p.ridge_world = std::move(*r);
    if (gate_) p.novelty_mm = gate_->novelty.novelty_mm(f.keypoints, f.observed);
    out.push_back(std::move(p));
  }
  if (skipped) *skipped = skip;
  refresh(out);
  return out;
}

// Frames of one observed set from which the initial guess is solved on the backend rather than by CHOLMOD.
constexpr size_t kBatchedArapFrames = 16;

void RatBodyFormer::refresh(std::vector<PreparedFrame>& frames) {
  const CanonicalModel& cm = canonical_;
  // Group frames by their observed set: one factorisation each, then one batched solve per group.
  std::map<std::vector<bool>, std::vector<size_t>> groups;
  for (size_t i = 0; i < frames.size(); ++i) groups[frames[i].observed].push_back(i);
  for (const auto& [observed, ids] : groups) {
    ArapSolver& solver = arap_for(observed);
    std::vector<geom::ArapFrame> targets;
    for (size_t i : ids) {
      PreparedFrame& p = frames[i];
      const RatParams& rp = cm.rats[p.rat];
      geom::ArapFrame af;
      af.hard_targets.resize(std::count(observed.begin(), observed.end(), true), 3);
      for (int k = 0, h = 0; k < cm.K(); ++k)
        if (observed[k]) af.hard_targets.row(h++) = p.keypoints.row(k) / rp.c_p(k);
      targets.push_back(std::move(af));
    }
    // Many frames go through the batched solver on the model's backend (geom::ArapBatch: float, to ~1e-6 of
    // the surface's size from the double reference); a few through CHOLMOD, which is faster for them (the
    // batched walk's parallelism is the frames: bench/RESULTS.md, "ARAP").
    std::vector<Eigen::MatrixXd> solved;
    const bool batched = initial_guess_solver_ == InitialGuessSolver::batched ||
                         (initial_guess_solver_ == InitialGuessSolver::by_frame_count && ids.size() >= kBatchedArapFrames);
    if (batched) {
      if (!solver.batch) solver.batch = std::make_unique<geom::ArapBatch>(be_, *solver.arap);
      solved = solver.batch->solve(targets, config_.arap_iterations);
    } else {
      solved = solver.arap->solve(targets, config_.arap_iterations);
    }
    for (size_t g = 0; g < ids.size(); ++g) {
      PreparedFrame& p = frames[ids[g]];
      p.initial.resize(cm.N(), 3);
      for (int j = 0; j < cm.N(); ++j)
        p.initial.row(j) = geom::surface_point_position(solved[g], cm.surface.F, cm.point_places[j]).transpose();
      if (p.ridge_world.rows() == cm.N()) {  // the ridge's points where it has them (set_ridge)
        const Eigen::MatrixXd r = p.transform.to_model(p.ridge_world);
        const RatParams& rp = cm.rats[p.rat];
        for (int j = 0; j < cm.N(); ++j)
          if (r.row(j).allFinite()) p.initial.row(j) = r.row(j) / rp.c_b(j);
      }
    }
  }
}

const std::vector<float>& RatBodyFormer::encoded_features(EncodedFeatures& e, const Eigen::MatrixXd& coords) {
  const PositionalEncodingConfig& c = canonical_.encoding;
  if (coords.cols() != c.eigenfunctions)
    throw std::invalid_argument("model: " + std::to_string(coords.cols()) + " positional coordinates per token, the encoding has " +
                                std::to_string(c.eigenfunctions));
  const uint32_t tokens = uint32_t(coords.rows()), features = uint32_t(c.features());
  if (e.values.size() == size_t(tokens) * features && e.coords.rows() == coords.rows() && e.coords.cols() == coords.cols() &&
      e.coords == coords)
    return e.values;
  e.coords = coords;
  e.values.assign(size_t(tokens) * features, 0.0f);
  if (tokens == 0) return e.values;
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> phi = coords.cast<float>();
  const Tensor t = be_.tensor(std::span<const float>(phi.data(), phi.size()));
  Tensor out = be_.tensor(e.values.size());
  be_.positional_encoding({tokens, uint32_t(c.eigenfunctions), uint32_t(c.frequencies), tokens, features, 0}, t, out);
  be_.read(out, e.values);
  return e.values;
}

std::vector<Eigen::MatrixXd> RatBodyFormer::forward(Batch& b) {
  const CanonicalModel& cm = canonical_;
  const int B = static_cast<int>(b.frames.size()), K = cm.K(), N = cm.N(), F = cm.encoding.features() + 3;
  std::vector<float> fp(size_t(B) * K * F), fb(size_t(B) * N * F), keep(size_t(B) * K);
  // Columns 3 … F − 1: the tokens' positional features, encoded on the backend (encoded_features).
  const std::vector<float>& enc_p = encoded_features(features_p_, cm.coords_p);
  const std::vector<float>& enc_b = encoded_features(features_b_, cm.coords_b);
  for (int f = 0; f < B; ++f) {
    const PreparedFrame& p = *b.frames[f];
    const RatParams& rp = cm.rats[p.rat];
    for (int i = 0; i < K; ++i) {
      float* row = &fp[(size_t(f) * K + i) * F];
      keep[size_t(f) * K + i] = p.observed[i] ? 1.0f : 0.0f;
      for (int a = 0; a < 3; ++a)
        row[a] = p.observed[i] ? float(p.keypoints(i, a) / rp.c_p(i) - (cm.p_tilde(i, a) + rp.t_p(i, a))) : 0.0f;
      std::copy_n(enc_p.begin() + size_t(i) * (F - 3), F - 3, row + 3);
    }
    for (int j = 0; j < N; ++j) {
      float* row = &fb[(size_t(f) * N + j) * F];
      for (int a = 0; a < 3; ++a) row[a] = float(p.initial(j, a) - (cm.b_tilde(j, a) + rp.t_b(j, a)));
      std::copy_n(enc_b.begin() + size_t(j) * (F - 3), F - 3, row + 3);
    }
  }
  b.f_p = be_.tensor(fp);
  b.f_b = be_.tensor(fb);
  b.keep = be_.tensor(keep);
  b.delta = be_.tensor(size_t(B) * N * 3);
  const nn::Network::Shape s{uint32_t(B), uint32_t(K), uint32_t(N)};
  network_->forward(be_, s, b.f_p, b.f_b, &b.keep, b.delta, b.cache);
  const std::vector<float> delta = be_.read(b.delta);
  b.delta_host.assign(B, Eigen::MatrixXd());
  std::vector<Eigen::MatrixXd> x(B);
  for (int f = 0; f < B; ++f) {
    const RatParams& rp = cm.rats[b.frames[f]->rat];
    Eigen::MatrixXd& d = b.delta_host[f];
    d.resize(N, 3);
    for (int j = 0; j < N; ++j)
      for (int a = 0; a < 3; ++a) d(j, a) = delta[(size_t(f) * N + j) * 3 + a];
    x[f] = (d + b.frames[f]->initial + rp.t_b).array().colwise() * rp.c_b.array();
  }
  return x;
}

void RatBodyFormer::backward(Batch& b, const std::vector<Eigen::MatrixXd>& dx, InputGradients* inputs) {
  const CanonicalModel& cm = canonical_;
  const int B = static_cast<int>(b.frames.size()), K = cm.K(), N = cm.N();
  if (static_cast<int>(dx.size()) != B) throw std::invalid_argument("model: one gradient per frame of the batch");
  std::vector<float> dd(size_t(B) * N * 3);
  for (int f = 0; f < B; ++f) {
    const RatParams& rp = cm.rats[b.frames[f]->rat];
    for (int j = 0; j < N; ++j)
      for (int a = 0; a < 3; ++a) dd[(size_t(f) * N + j) * 3 + a] = float(rp.c_b(j) * dx[f](j, a));
  }
  Tensor ddelta = be_.tensor(dd);
  const nn::Network::Shape s{uint32_t(B), uint32_t(K), uint32_t(N)};
  if (!inputs) {
    network_->backward(be_, s, b.f_p, b.f_b, &b.keep, b.cache, ddelta);
    return;
  }
  const int F = cm.encoding.features() + 3;
  Tensor dfp = be_.tensor(size_t(B) * K * F), dfb = be_.tensor(size_t(B) * N * F);
  network_->backward(be_, s, b.f_p, b.f_b, &b.keep, b.cache, ddelta, &dfp, &dfb);
  const std::vector<float> gp = be_.read(dfp), gb = be_.read(dfb);
  inputs->keypoints.assign(B, Eigen::MatrixXd::Zero(K, 3));
  inputs->points.assign(B, Eigen::MatrixXd::Zero(N, 3));
  for (int f = 0; f < B; ++f) {
    for (int i = 0; i < K; ++i)
      if (b.frames[f]->observed[i])
        for (int a = 0; a < 3; ++a) inputs->keypoints[f](i, a) = gp[(size_t(f) * K + i) * F + a];
    for (int j = 0; j < N; ++j)
      for (int a = 0; a < 3; ++a) inputs->points[f](j, a) = gb[(size_t(f) * N + j) * F + a];
  }
}

std::vector<Eigen::MatrixXd> RatBodyFormer::predict_world(const std::vector<PreparedFrame>& frames, int chunk, Gating gating) {
  std::vector<Eigen::MatrixXd> out;
  out.reserve(frames.size());
  const bool gated = gating == Gating::apply && gates();
  for (size_t i = 0; i < frames.size(); i += chunk) {
    Batch b;
    for (size_t k = i; k < std::min(frames.size(), i + chunk); ++k) b.frames.push_back(&frames[k]);
    const auto x = forward(b);
    for (size_t k = 0; k < x.size(); ++k) {
      const PreparedFrame& p = *b.frames[k];
      Eigen::MatrixXd world = p.transform.to_world(x[k]);
      if (gated && p.ridge_world.rows() == world.rows()) {
        const double w = gate_->weight(p.novelty_mm);
        for (Eigen::Index j = 0; j < world.rows(); ++j)
          if (p.ridge_world.row(j).allFinite()) world.row(j) = p.ridge_world.row(j) + w * (world.row(j) - p.ridge_world.row(j));
      }
      out.push_back(std::move(world));
    }
  }
  return out;
}

double NoveltyGate::weight(std::optional<double> novelty_mm) const {
  if (!novelty_mm) return 0;
  const double full = full_fraction * limit_mm;
  if (*novelty_mm <= full) return 1;
  if (*novelty_mm >= limit_mm) return 0;
  return (limit_mm - *novelty_mm) / (limit_mm - full);
}

NoveltyGate NoveltyGate::fit(const std::vector<std::string>& keypoint_names, const std::vector<Frame>& train,
                             const std::vector<Frame>& val) {
  NoveltyGate g;
  g.novelty = PoseNovelty::fit(keypoint_names, train);
  std::vector<std::optional<double>> checked;
  if (!val.empty()) {
    checked = g.novelty.novelty_mm(val);
    g.limit_from = "validation frames";
  } else {  // five contiguous folds of the training frames, each against the others
    constexpr size_t kFolds = 5;
    for (size_t fold = 0; fold < kFolds; ++fold) {
      const size_t lo = fold * train.size() / kFolds, hi = (fold + 1) * train.size() / kFolds;
      std::vector<Frame> rest(train.begin(), train.begin() + static_cast<std::ptrdiff_t>(lo));
      rest.insert(rest.end(), train.begin() + static_cast<std::ptrdiff_t>(hi), train.end());
      if (rest.empty() || lo == hi) continue;
      PoseNovelty others;
      try {
        others = PoseNovelty::fit(keypoint_names, rest);
      } catch (const InputError&) {
        continue;  // no body frame in the other folds: this fold says nothing
      }
      for (size_t i = lo; i < hi; ++i) checked.push_back(others.novelty_mm(train[i].keypoints, train[i].observed));
    }
    g.limit_from = "training frames' folds";
  }
  const auto q = quantile_of(checked, 0.9);
  if (!q || !(*q > 0)) throw InputError("novelty gate: no " + g.limit_from + " frame's pose novelty could be judged, so no limit can be set");
  g.limit_mm = *q;
  return g;
}

}  // namespace ratbody::model
