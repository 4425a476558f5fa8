#include "ratbody/model/train.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"
#include "ratbody/model/batch_losses.hpp"
#include "ratbody/nn/adamw.hpp"

namespace ratbody::model {

std::string TrainOptions::to_json() const {
  nlohmann::json j{{"epochs", epochs}, {"batch", batch}, {"lr", lr}, {"warmup_epochs", warmup_epochs},
                   {"final_lr_fraction", final_lr_fraction}, {"weight_decay", weight_decay},
                   {"lambda_p", lambda_p}, {"seed", seed}, {"ct_every", ct_every}, {"fit_steps", fit.steps},
                   {"fit_lr", fit.lr}, {"fit_weight_p", fit.weight_p}, {"fit_max_frames", fit.max_frames},
                   {"fit_keypoint_params", fit.keypoint_params}};
  if (new_rat_practice > 0) j["new_rat_practice"] = new_rat_practice;  // absent when 0: older checkpoints resume
  if (average_epochs > 0) j["average_epochs"] = average_epochs;
  return j.dump();
}

Errors evaluate_frames(RatBodyFormer& model, const std::vector<PreparedFrame>& frames) {
  Errors e;
  double sum_m = 0, sum_i = 0;
  for (size_t i = 0; i < frames.size(); i += 64) {
    RatBodyFormer::Batch b;
    for (size_t k = i; k < std::min(frames.size(), i + 64); ++k) b.frames.push_back(&frames[k]);
    const auto x = model.forward(b);
    for (size_t k = 0; k < x.size(); ++k) {
      const PreparedFrame& p = *b.frames[k];
      const RatParams& rp = model.canonical().rats[p.rat];
      // The initial guess in the rat's size: c_B ⊙ b̂.
      const Eigen::MatrixXd init = p.initial.array().colwise() * rp.c_b.array();
      for (int j = 0; j < model.canonical().N(); ++j) {
        if (!p.target_mask[j]) continue;
        sum_m += (x[k].row(j) - p.target.row(j)).norm();
        sum_i += (init.row(j) - p.target.row(j)).norm();
        ++e.points;
      }
    }
  }
  const double s = model.canonical().unit_mm;
  if (e.points) e.model_mm = s * sum_m / e.points, e.initial_mm = s * sum_i / e.points;
  return e;
}

namespace {

double learning_rate(const TrainOptions& o, int epoch, int step_in_epoch, int steps_per_epoch) {
  const double t = epoch + double(step_in_epoch) / steps_per_epoch;  // epochs elapsed
  if (t < o.warmup_epochs) return o.lr * (t + 1.0 / steps_per_epoch) / o.warmup_epochs;
  const double u = (t - o.warmup_epochs) / std::max(1, o.epochs - o.warmup_epochs);
  return o.lr * (o.final_lr_fraction + (1 - o.final_lr_fraction) * 0.5 * (1 + std::cos(std::numbers::pi * std::min(u, 1.0))));
}

TrainingState capture(RatBodyFormer& model, const nn::AdamW& adam) {
  TrainingState s;
  for (const auto& m : adam.first_moments()) s.adam_m.push_back(model.backend().read(m));
  for (const auto& v : adam.second_moments()) s.adam_v.push_back(model.backend().read(v));
  s.steps = adam.steps();
  return s;
}

}  // namespace

TrainResult train(RatBodyFormer& model, const std::vector<PreparedFrame>& train_frames_in,
                  const std::vector<PreparedFrame>& val_frames_in, const TrainOptions& o,
                  const std::function<void(const EpochReport&)>& progress) {
  // A round that changes c_P changes the initial guesses (P' = x_model / c_P): the frames are re-solved after
  // each such round (and after resuming), so they are copied.
  const bool moves_c_p = o.ct_every > 0 && o.fit.keypoint_params && !o.dataset_dir.empty() && o.calibration;
  std::vector<PreparedFrame> train_copy, val_copy;
  if (moves_c_p) train_copy = train_frames_in, val_copy = val_frames_in;
  const std::vector<PreparedFrame>& train_frames = moves_c_p ? train_copy : train_frames_in;
  const std::vector<PreparedFrame>& val_frames = moves_c_p ? val_copy : val_frames_in;
  auto refresh = [&] {
    model.refresh(train_copy);
    model.refresh(val_copy);
  };
  if (train_frames.empty()) throw InputError("train: the split has no labelled training frames");
  if (o.epochs < 1 || o.batch < 1) throw InputError("train: epochs and batch must be >= 1");
  if (o.out.empty()) throw InputError("train: --out is required");
  if (o.average_epochs < 0 || o.average_epochs > o.epochs)
    throw InputError("train: the epochs averaged must be in [0, epochs]");
  if (!(o.new_rat_practice >= 0 && o.new_rat_practice <= 1))
    throw InputError("train: the new-rat practice fraction must be in [0, 1]");
  Backend& be = model.backend();
  AdamWOp hyper;
  hyper.weight_decay = float(o.weight_decay);
  auto params = model.network().parameters();
  nn::AdamW adam(be, params, hyper);
  const std::string state_path = o.out + ".train";
  // The best epoch so far is kept under a staged name and renamed onto `out` when the run is over, so that a run
  // killed (or stopped) before its end leaves no model under the final name that looks like the finished one.
  const std::string best_path = o.out + ".best";
  TrainResult result;
  int start = 0;
  std::vector<std::vector<float>> weight_sum;  // weight averaging: the weights summed over the epochs averaged so far
  int averaged = 0;
  if (o.resume) {
    if (!std::filesystem::exists(state_path)) throw InputError(state_path + ": no training checkpoint to resume from");
    TrainingState st;
    auto loaded = load_checkpoint(state_path, be, &st);
    if (st.options_json != o.to_json())
      throw InputError(state_path + ": was written with other training options (" + st.options_json + ")");
    // Take over the weights and the per-rat parameters, then the optimiser's moments.
    auto src = loaded->network().parameters();
    for (size_t i = 0; i < params.size(); ++i) be.copy(*src[i].value, *params[i].value);
    model.canonical().rats = loaded->canonical().rats;
    adam.restore(be, st.adam_m, st.adam_v, st.steps);
    start = st.epoch;
    if (moves_c_p) refresh();  // the initial guesses of the restored c_P, as the interrupted run had them
    result.best_val_mm = st.best_val_mm;
    result.best_epoch = st.best_epoch;
    weight_sum = std::move(st.weight_sum), averaged = st.averaged;
  }
  for (const std::string& p : {o.out, best_path, state_path}) remove_stale_temporaries(p);
  if (start < o.epochs) {
    // A model under the final name is an earlier run's: this one replaces it when it ends, and until then nothing
    // stands there that could be taken for its result.
    std::error_code ec;
    std::filesystem::remove(o.out, ec);
    if (ec) throw InputError(o.out + ": cannot remove the earlier model before training: " + ec.message());
  }

  // New-rat practice (TrainOptions::new_rat_practice): a copy of every training frame whose rat is that rat as a
  // new one starts. Those parameters are appended to the rats during training only (checkpoints hold the met rats
  // alone) and follow the met rats' after every C, T round.
  CanonicalModel& cm = model.canonical();
  const size_t met = cm.rats.size();
  std::vector<PreparedFrame> practice;
  struct DropPractice {  // however train() ends, the model it returns holds the met rats alone
    std::vector<RatParams>& rats;
    size_t met;
    ~DropPractice() { rats.erase(rats.begin() + static_cast<std::ptrdiff_t>(std::min(met, rats.size())), rats.end()); }
  } drop_practice{cm.rats, met};
  auto set_practice = [&] {
    const std::vector<RatParams> real(cm.rats.begin(), cm.rats.begin() + met);
    cm.rats.resize(met);
    for (const auto& r : real) cm.rats.push_back(cm.new_rat_params(r.individual + " (as new)", r.size, real));
    model.refresh(practice);
  };
  if (o.new_rat_practice > 0) {
    for (const auto& r : cm.rats)
      if (!(r.size > 0)) throw InputError("train: new-rat practice needs every rat's size, and " + r.individual + " has none");
    practice = train_frames;
    for (auto& p : practice) p.rat += static_cast<int>(met);
    set_practice();
  }
  auto save = [&](const std::string& path, const TrainingState* state) {
    const std::vector<RatParams> extra(cm.rats.begin() + met, cm.rats.end());
    cm.rats.resize(met);
    try {
      save_checkpoint(path, model, state);
    } catch (...) {
      cm.rats.insert(cm.rats.end(), extra.begin(), extra.end());
      throw;
    }
    cm.rats.insert(cm.rats.end(), extra.begin(), extra.end());
  };

  // Each rat's frames and masks for the C, T rounds (read once, a bounded number).
  std::vector<FitSet> fit_sets;
  if (o.ct_every > 0 && !o.dataset_dir.empty() && o.calibration)
    for (size_t r = 0; r < met; ++r)
      fit_sets.push_back(load_fit_set(train_frames, static_cast<int>(r), o.fit.max_frames, o.dataset_dir, *o.calibration));

  BatchLosses losses(be, model.canonical().consistency);
  const int n = static_cast<int>(train_frames.size());
  const int steps_per_epoch = (n + o.batch - 1) / o.batch;
  const double unit = model.canonical().unit_mm;
  auto t_begin = std::chrono::steady_clock::now();
  for (int epoch = start; epoch < o.epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    EpochReport rep;
    rep.epoch = epoch + 1, rep.epochs = o.epochs;
    if (o.ct_every > 0 && epoch > 0 && epoch % o.ct_every == 0 && !fit_sets.empty()) {
      rep.fitted = true;
      for (size_t r = 0; r < fit_sets.size(); ++r) {
        if (fit_sets[r].frames.empty()) continue;
        const FitReport fr = fit_rat_params(model, static_cast<int>(r), fit_sets[r].frames, fit_sets[r].views, o.fit);
        rep.fit_silhouette_before += fr.silhouette_before, rep.fit_silhouette_after += fr.silhouette_after;
      }
      if (moves_c_p) refresh();
      if (!practice.empty()) set_practice();
    }
    // The epoch's order depends only on (seed, epoch): a resumed run sees the same batches.
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::mt19937_64 rng(o.seed * 1000003ull + uint64_t(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<const PreparedFrame*> source(n);  // each frame as its own rat, or in practice as a new one
    std::bernoulli_distribution as_new(o.new_rat_practice);
    for (int k = 0; k < n; ++k) source[k] = !practice.empty() && as_new(rng) ? &practice[order[k]] : &train_frames[order[k]];
    double sum3 = 0, sump = 0;
    for (int s = 0; s < steps_per_epoch; ++s) {
      RatBodyFormer::Batch b;
      for (int k = s * o.batch; k < std::min(n, (s + 1) * o.batch); ++k) b.frames.push_back(source[k]);
      const auto x = model.forward(b);
      std::vector<Eigen::MatrixXd> dx;
      const double B = double(x.size());
      const BatchLossValues lv = losses.evaluate(b.frames, x, 1.0 / B, o.lambda_p / B, dx);  // on the backend
      if (!std::isfinite(lv.l3d) || !std::isfinite(lv.lp)) {
        // Stop before the step: weights that took a NaN or infinite gradient would be saved as the model.
        std::string which;
        for (const PreparedFrame* f : b.frames)
          which += (which.empty() ? "" : ", ") + f->session + "/" + f->individual + "/" + std::to_string(f->frame);
        char values[96];
        std::snprintf(values, sizeof values, "L_3D %g, L_p %g", lv.l3d, lv.lp);
        throw InputError("train: the loss of epoch " + std::to_string(epoch + 1) + ", batch " + std::to_string(s + 1) + " of " +
                         std::to_string(steps_per_epoch) + " is not finite (" + values + "; its frames " + which +
                         "): stopped before the weights took it, nothing of this epoch saved (a lower --lr?)");
      }
      sum3 += lv.l3d, sump += lv.lp;
      model.backward(b, dx);
      rep.lr = learning_rate(o, epoch, s, steps_per_epoch);
      adam.step(be, float(rep.lr));
    }
    // A finite loss can still take a step to NaN or infinite weights (a learning rate far too high): the last
    // batch's step is not followed by a loss that would show it, so the weights are checked before they are saved.
    for (const auto& p : params)
      for (float w : be.read(*p.value))
        if (!std::isfinite(w))
          throw InputError("train: after the step of epoch " + std::to_string(epoch + 1) + ", batch " +
                           std::to_string(steps_per_epoch) + " of " + std::to_string(steps_per_epoch) + " the weights " +
                           p.name + " are not finite: stopped, nothing of this epoch saved (a lower --lr?)");
    rep.train_l3d_mm = unit * sum3 / n;
    rep.train_lp_mm = unit * sump / n;
    if (!val_frames.empty()) rep.val_mm = evaluate_frames(model, val_frames).model_mm;
    const bool improved = val_frames.empty() || result.best_val_mm < 0 || rep.val_mm < result.best_val_mm;
    if (improved) {
      result.best_val_mm = rep.val_mm, result.best_epoch = epoch + 1;
      save(best_path, nullptr);
    }
    rep.best_val_mm = result.best_val_mm, rep.best_epoch = result.best_epoch;
    if (o.average_epochs > 0 && epoch >= o.epochs - o.average_epochs) {
      // Summed in float in a fixed order, so a resumed run sums the same bytes.
      if (weight_sum.empty())
        for (const auto& p : params) weight_sum.emplace_back(p.value->size(), 0.0f);
      for (size_t i = 0; i < params.size(); ++i) {
        const std::vector<float> w = be.read(*params[i].value);
        for (size_t k = 0; k < w.size(); ++k) weight_sum[i][k] += w[k];
      }
      ++averaged;
    }
    TrainingState st = capture(model, adam);
    st.epoch = epoch + 1, st.best_val_mm = result.best_val_mm, st.best_epoch = result.best_epoch;
    st.options_json = o.to_json();
    st.weight_sum = weight_sum, st.averaged = averaged;
    save(state_path, &st);
    const auto t1 = std::chrono::steady_clock::now();
    rep.seconds = std::chrono::duration<double>(t1 - t0).count();
    const double per_epoch = std::chrono::duration<double>(t1 - t_begin).count() / (epoch + 1 - start);
    rep.eta_seconds = per_epoch * (o.epochs - epoch - 1);
    result.epochs.push_back(rep);
    if (progress) progress(rep);
  }
  if (averaged > 0) {
    // The averaged weights replace the network's (the run is over); kept when they validate better than the best epoch.
    for (size_t i = 0; i < params.size(); ++i) {
      std::vector<float> w = weight_sum[i];
      for (float& x : w) x /= float(averaged);
      be.write(*params[i].value, w);
    }
    result.average_val_mm = val_frames.empty() ? -1 : evaluate_frames(model, val_frames).model_mm;
    result.kept_average = val_frames.empty() || result.average_val_mm < result.best_val_mm;
    if (result.kept_average) save(o.out, nullptr);
  }
  // The run is over: its model goes under the final name (a resumed run that finds it there already ended).
  std::error_code ec;
  if (result.kept_average) {
    std::filesystem::remove(best_path, ec);
  } else if (std::filesystem::exists(best_path)) {
    std::filesystem::rename(best_path, o.out, ec);
    if (ec) throw InputError(o.out + ": cannot rename " + best_path + " onto it: " + ec.message());
  } else if (!std::filesystem::exists(o.out)) {
    throw InputError(best_path + ": the best epoch's model is missing (removed?); train again without --resume");
  }
  return result;
}

}  // namespace ratbody::model
