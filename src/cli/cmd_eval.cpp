// ratbody eval: a trained model on a split's test frames against ground-truth markers, with the ARAP initial
// guess, a ridge regression in the body frame and a MAMMAL-style template fit as baselines, the worst 50-frame
// window and the train / validation gap; report.json, report.md and histogram.png (include/ratbody/eval/report.hpp).
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <algorithm>
#include <random>
#include <fstream>
#include <map>
#include <sstream>
#include <optional>
#include <set>
#include <tuple>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/dataset_options.hpp"
#include "cli/new_rat_options.hpp"
#include "cli/smoothing_choice.hpp"
#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"
#include "ratbody/eval/report.hpp"
#include "ratbody/geom/umeyama.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/fit_rat.hpp"
#include "ratbody/model/new_rat.hpp"
#include "ratbody/model/observed_keypoints.hpp"
#include "ratbody/model/pose_novelty.hpp"
#include "ratbody/model/keypoint_dropout.hpp"
#include "ratbody/model/keypoint_noise.hpp"
#include "ratbody/model/ridge_baseline.hpp"
#include "ratbody/model/template_fit.hpp"
#include "ratbody/model/train.hpp"

namespace ratbody::cli {
namespace {

std::string today() {
  std::time_t t = std::time(nullptr);
  char b[16];
  std::strftime(b, sizeof b, "%Y-%m-%d", std::gmtime(&t));
  return b;
}

// truth_markers.csv by (session, individual, frame): point name → position (world mm).
using TruthKey = std::tuple<std::string, std::string, int>;
using TruthIndex = std::map<TruthKey, std::map<std::string, Eigen::Vector3d>>;

TruthIndex index_truth(const std::vector<data::TruthMarkerRow>& rows) {
  TruthIndex t;
  for (const auto& r : rows) t[{r.session, r.individual, r.frame}][r.marker] = Eigen::Vector3d(r.x, r.y, r.z);
  return t;
}

// The targets of frames whose rat has no labelled markers, from the truth rows named like the model's points.
// Returns the number of frames that got targets this way.
int add_truth_targets(const TruthIndex& truth, const model::CanonicalModel& cm, std::vector<model::PreparedFrame>& frames) {
  int n = 0;
  for (auto& p : frames) {
    if (p.targets() > 0) continue;
    auto it = truth.find({p.session, p.individual, p.frame});
    if (it == truth.end()) continue;
    for (int j = 0; j < cm.N(); ++j) {
      auto t = it->second.find(cm.point_names[j]);
      if (t == it->second.end()) continue;
      p.target.row(j) = p.transform.to_model(t->second.transpose());
      p.target_mask[j] = true;
    }
    n += p.targets() > 0;
  }
  return n;
}

// The rows of `P` whose keypoints are observed (k×3).
Eigen::MatrixXd observed_rows(const Eigen::MatrixXd& P, const std::vector<bool>& observed) {
  Eigen::MatrixXd out(std::count(observed.begin(), observed.end(), true), 3);
  for (Eigen::Index i = 0, r = 0; i < P.rows(); ++i)
    if (observed[i]) out.row(r++) = P.row(i);
  return out;
}

int run(const std::vector<std::string>& argv) {
  Args a("eval", "Evaluate a model on a split's test frames; write report.json, report.md and histogram.png.");
  a.required_option("model", "model file from `ratbody train`; several, comma-separated (trained on the same split, e.g. with other --seed): their mean is evaluated, and each point's spread over them is written with the predictions (predictions.csv) and ranked against the error");
  add_dataset_options(a, "split name in splits.json; its test frames are evaluated");
  a.required_option("out", "report folder (created): report.json, report.md, histogram.png, predictions.csv")
      .alias("report", "out");
  add_new_rat_option(a);
  add_new_rat_fit_options(a);
  a.option("keypoint-noise", "0", "add Gaussian noise of this per-axis sigma (mm) to the test keypoints")
      .option("noise-seed", "1", "seed of --keypoint-noise, --keypoint-dropout and --noisy-copies")
      .option("keypoint-dropout", "0", "make each observed test keypoint missing with this probability (a detector's misses; at least 3 stay per frame), in [0, 0.9]")
      .option("noisy-copies", "0", "test-time augmentation: also predict each test frame from this many copies of its keypoints with Gaussian noise of --noisy-copies-sigma; the mean of all is evaluated and each point's spread over them written and ranked against the error, as an ensemble's (0: none)")
      .alias("tta", "noisy-copies")
      .option("noisy-copies-sigma", "4", "per-axis sigma (mm) of --noisy-copies' keypoint noise")
      .alias("tta-sigma", "noisy-copies-sigma")
      .option("train-frames", "400", "at most this many of the split's training frames (evenly spaced) are scored for the train / validation gap (0: none)")
      .flag("no-template-fit", "leave out the template-fit (MAMMAL-style) baseline")
      .boolean("novelty-gate", false, "fade the network's correction of a ridge guess out on frames beyond the poses the model was validated on (docs/model.md); a model from before it kept its training poses gets those `train` would keep, from the split's frames; the model with and without it are both reported");
  add_smoothing_option(a);
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  backend_name(a);
  const SmoothingRequest smoothing = smoothing_request(a, "eval");
  const std::string model_arg = a.str("model"), dir = a.str("data"), split_name = a.str("split");
  std::vector<std::string> model_paths;
  {
    std::stringstream ss(model_arg);
    for (std::string x; std::getline(ss, x, ',');)
      if (!x.empty()) model_paths.push_back(x);
    if (model_paths.empty()) throw BadInput("eval: --model names no file");
  }
  const std::string model_path = model_paths[0];
  const std::string report_dir = a.str("out");
  const NewRatFit fit = new_rat_fit(a);
  const long tto = fit.steps;
  const double tto_prior = fit.prior, tto_contour = fit.contour;
  const long gap_frames = a.integer_in("train-frames", 0, 100000000);
  const bool in_guises = a.on("new-rat-per-point");
  const double noise = a.number_in("keypoint-noise", 0, 1e6);
  const double dropout = a.number_in("keypoint-dropout", 0, 0.9);
  const long noise_seed = a.integer("noise-seed");
  const long tta = a.integer_in("noisy-copies", 0, 1000);
  const double tta_sigma = a.number_in("noisy-copies-sigma", 0, 1e6, Ends::open_low);
  auto be = backend_from(a);
  auto m = model::load_checkpoint(model_path, *be);
  const data::Dataset d = [&] {
    data::Dataset x = data::read_dataset(dir);
    // A model trained on this dataset left out the keypoints no frame observes (train does so): so does eval.
    if (x.keypoint_names != m->canonical().keypoint_names) model::drop_unobserved_keypoints(x);
    return x;
  }();
  const data::Split& split = split_named(d, a);
  if (d.keypoint_names != m->canonical().keypoint_names)
    throw BadInput(dir + "/dataset.json: keypoints differ from the model's (" + model_path + ")");
  const auto all = model::dataset_frames(d);
  // The split's labelled training and validation frames: the ridge baseline's, the novelty gate's, the gap's.
  const std::vector<model::Frame> train_lab = model::frames_in(all, split.train, true);
  const std::vector<model::Frame> val_lab = model::frames_in(all, split.val, true);
  // The novelty gate: the model's own, or (a model from before it was kept) the one train would have made.
  std::string gate_origin = "kept in the model";
  const bool gated = a.on("novelty-gate");
  m->apply_novelty_gate(gated);
  if (!m->novelty_gate()) {
    try {
      m->set_novelty_gate(model::NoveltyGate::fit(d.keypoint_names, train_lab, val_lab));
      gate_origin = "fitted by eval from the split's frames, as train would (the model predates the gate)";
    } catch (const InputError& e) {
      gate_origin.clear();
      std::printf("eval: no novelty gate: %s\n", e.what());
    }
  }
  // Every frame of the test ranges, labelled or not: the noise and the smoothing act on whole tracks, as on a
  // lab's file, and a new rat's test-time optimisation reads them all.
  const std::vector<model::Frame> test_clean = model::frames_in(all, split.test, false);
  std::vector<model::Frame> test_all = test_clean;
  if (noise > 0) {  // every method sees the same noisy keypoints
    std::mt19937_64 rng(static_cast<uint64_t>(noise_seed));
    std::normal_distribution<double> g(0, noise);
    for (auto& f : test_all) model::add_keypoint_noise(f, g, rng);
  }
  long dropped = 0;
  if (dropout > 0) {  // every method sees the same missing keypoints
    std::mt19937_64 rng(static_cast<uint64_t>(noise_seed) * 2654435761ull + 7);
    for (auto& f : test_all) dropped += model::drop_keypoints(f, dropout, 3, rng);
  }
  smooth_as_asked(smoothing, "eval", d.keypoint_names, test_all);
  // The scored frames: those with labelled markers, then rats without beads on the simulator's evaluation-only
  // ground truth where the dataset has it.
  const TruthIndex truth = index_truth(data::read_truth_markers(dir, d));
  auto scored = [&](const std::vector<model::Frame>& frames) {
    std::vector<model::Frame> out;
    for (const auto& f : frames)
      if (!f.markers.empty()) out.push_back(f);
    for (const auto& f : frames)
      if (f.markers.empty() && truth.count({f.session, f.individual, f.frame})) out.push_back(f);
    return out;
  };
  auto test_raw = scored(test_all);
  if (test_raw.empty())
    throw BadInput(dir + ": split " + split_name + " has no test frames with labelled markers (or truth_markers.csv rows)");
  const std::vector<model::Frame> clean_raw = noise > 0 ? scored(test_clean) : std::vector<model::Frame>{};

  // Rats the model has not met: C, T from the met rats at the new rat's size, then fitted on its test frames' masks.
  std::set<std::string> new_rats;
  std::map<size_t, model::RatParams> at_start;  // a new rat's parameters before the test-time round
  for (const auto& f : test_raw)
    if (m->canonical().rat_index(f.individual) < 0) new_rats.insert(f.individual);
  std::vector<model::RatParams> met = m->canonical().rats;  // before any new rat joins them
  if (!new_rats.empty())
    for (auto& r : met)  // a checkpoint from before the rats' sizes were kept: read them off this dataset's frames
      if (!(r.size > 0) && std::any_of(all.begin(), all.end(), [&](const model::Frame& f) {
            return f.individual == r.individual && f.observed_count() >= 3;
          }))
        r.size = m->canonical().keypoint_length_params(r.individual, all).c_b(0);
  std::map<int, std::vector<model::Guise>> guises;  // a new rat's index → its met rats' guises (model/new_rat.hpp)
  for (const auto& rat : new_rats) {
    std::vector<model::Frame> frames;
    for (const auto& f : test_all)
      if (f.individual == rat) frames.push_back(f);
    auto& rats = m->canonical().rats;
    rats.push_back(m->canonical().new_rat_params(rat, frames, met));
    const int rat_index = static_cast<int>(rats.size()) - 1;
    at_start.emplace(rat_index, rats.back());
    auto& gs = guises[rat_index];
    if (in_guises) gs = model::new_rat_guises(m->canonical(), rat, rats.back().size, met);
    const std::vector<int> unguised = model::points_in_no_guise(m->canonical().N(), gs);
    std::printf("eval: %s is new to the model: size %.3f from keypoint lengths, C and T from the %zu rat%s it met", rat.c_str(),
                rats.back().size, met.size(), met.size() == 1 ? "" : "s");
    if (in_guises)
      std::printf(", %zu of its %d points each in the guise of the rat that carries its bead (%zu guise%s)",
                  m->canonical().N() - unguised.size(), m->canonical().N(), gs.size(), gs.size() == 1 ? "" : "s");
    std::printf("\n");
    if (tto > 0 && d.calibration) {
      // The round fits the parameters each point is predicted with: every guise's, and the start's where some point
      // is in no guise.
      model::FitOptions fo;
      fo.steps = static_cast<int>(tto);
      fo.keypoint_params = fit.keypoint_params;
      fo.weight_prior = tto_prior;
      fo.weight_contour = tto_contour;
      // The round's frames and their masks, chosen and read once: which frames have masks does not depend on C, T.
      std::vector<model::Frame> round_frames;
      std::vector<std::vector<model::SilhouetteView>> round_views;
      {
        const auto prepared = m->prepare(frames);
        auto chosen = model::load_fit_set(prepared, rat_index, fo.max_frames, dir, *d.calibration);
        for (const auto* p : chosen.frames)
          round_frames.push_back(*std::find_if(frames.begin(), frames.end(), [&](const model::Frame& f) {
            return f.session == p->session && f.frame == p->frame;
          }));
        round_views = std::move(chosen.views);
      }
      // On those frames prepared with the rat's current C_P; L_s and L_c on the points these parameters predict.
      auto round = [&](const std::string& what, const std::vector<int>& points) {
        const auto prepared = m->prepare(round_frames);
        if (prepared.size() != round_frames.size()) throw std::logic_error("eval: a round frame could not be prepared");
        std::vector<const model::PreparedFrame*> on_frames;
        for (const auto& p : prepared) on_frames.push_back(&p);
        model::FitOptions on = fo;
        if (fo.keypoint_params) on.points = points;  // the C_B, T_B-only round fits every point's own C_B, T_B anyway
        const auto fr = model::fit_rat_params(*m, rat_index, on_frames, round_views, on);
        std::printf("eval: %s%s: test-time optimisation on %d frames: L_s %.2f -> %.2f px, L_p %.2f -> %.2f mm, drift R %.2f mm²",
                    rat.c_str(), what.c_str(), fr.frames, fr.silhouette_before, fr.silhouette_after, fr.consistency_before,
                    fr.consistency_after, fr.prior_after);
        if (tto_contour > 0 && fo.keypoint_params) std::printf(", L_c %.2f -> %.2f px²", fr.contour_before, fr.contour_after);
        if (tto_contour > 0 && !fo.keypoint_params) std::printf(" (no L_c: the C_B, T_B-only round does not have it)");
        std::printf("\n");
        std::fflush(stdout);
      };
      if (!unguised.empty()) round("", gs.empty() ? std::vector<int>{} : unguised);
      const model::RatParams start = rats[rat_index];
      for (auto& g : gs) {
        rats[rat_index] = g.params;
        rats[rat_index].individual = rat;
        round(" in the guise of " + g.as, g.points);
        g.params = rats[rat_index];
      }
      rats[rat_index] = start;
    }
  }
  int skipped = 0;
  auto test = m->prepare(test_raw, &skipped);
  // The ARAP baseline has no silhouettes: a new rat's initial guess is prepared with its starting C, T
  // (new_rat_params), not those the model's test-time round fitted (else the baseline would move with the method).
  // A model that starts from the ridge (set_ridge) has the ridge as its b̂: the ARAP baseline is prepared without it.
  std::vector<model::PreparedFrame> baseline_frames;
  const std::optional<model::RidgeBaseline> model_ridge = m->ridge();
  auto arap_prepare = [&](const std::vector<model::Frame>& frames) {
    m->set_ridge(std::nullopt);
    try {
      auto out = m->prepare(frames);
      m->set_ridge(model_ridge);
      return out;
    } catch (...) {
      m->set_ridge(model_ridge);
      throw;
    }
  };
  if ((tto > 0 && !at_start.empty()) || model_ridge) {
    const auto fitted = m->canonical().rats;
    if (tto > 0) for (const auto& [i, params] : at_start) m->canonical().rats[i] = params;
    baseline_frames = arap_prepare(test_raw);
    m->canonical().rats = fitted;
  }
  const std::vector<model::PreparedFrame>& baseline = baseline_frames.empty() ? test : baseline_frames;
  if (baseline.size() != test.size()) throw std::logic_error("eval: the baseline's frames differ from the model's");
  const int truth_frames = add_truth_targets(truth, m->canonical(), test);
  auto pred = m->predict_world(test);
  for (const auto& [rat, gs] : guises) model::predict_in_guises(*m, rat, gs, test_raw, test, pred);
  // The other side of the novelty gate (with it when it is off, without when on), where it can change predictions;
  // for one model only (an ensemble's mean would be set against its first member's other side).
  std::vector<Eigen::MatrixXd> pred_other;
  if (m->can_gate() && model_paths.size() == 1 && tta == 0) {
    m->apply_novelty_gate(!gated);
    pred_other = m->predict_world(test);
    for (const auto& [rat, gs] : guises) model::predict_in_guises(*m, rat, gs, test_raw, test, pred_other);
    m->apply_novelty_gate(gated);
  }
  // An ensemble (several --model): every model predicts the same frames with its own C, T (and ridge); the mean is
  // the prediction, the RMS distance of the members from it each point's spread.
  std::vector<Eigen::MatrixXd> pred_first, spread;
  std::string tta_text;
  if (tta > 0) {
    char t[96];
    std::snprintf(t, sizeof t, " and %ld noisy copies of the keypoints (sigma %.1f mm)", tta, tta_sigma);
    tta_text = t;
  }
  if (model_paths.size() > 1 || tta > 0) {
    if (!new_rats.empty())
      throw BadInput("eval: an ensemble (several --model, or --noisy-copies) is for rats the models have met; " + *new_rats.begin() + " is new");
    std::vector<std::vector<Eigen::MatrixXd>> members{pred};
    // Test-time augmentation: the first model on noisy copies of the test keypoints (seeded by --noise-seed).
    std::mt19937_64 tta_rng(static_cast<uint64_t>(noise_seed) * 6364136223846793005ull + 1442695040888963407ull);
    std::normal_distribution<double> tta_noise(0, tta_sigma);
    for (long c = 0; c < tta; ++c) {
      std::vector<model::Frame> noisy = test_raw;
      for (auto& f : noisy) model::add_keypoint_noise(f, tta_noise, tta_rng);
      const auto prepared = m->prepare(noisy);
      if (prepared.size() != test.size()) throw std::logic_error("eval: --noisy-copies' copies lost frames");
      members.push_back(m->predict_world(prepared));
    }
    for (size_t i = 1; i < model_paths.size(); ++i) {
      auto other = model::load_checkpoint(model_paths[i], *be);
      if (!other->novelty_gate()) other->set_novelty_gate(m->novelty_gate());
      other->apply_novelty_gate(gated);
      if (other->canonical().point_names != m->canonical().point_names || other->canonical().keypoint_names != m->canonical().keypoint_names)
        throw BadInput("eval: " + model_paths[i] + " has other points or keypoints than " + model_path + " (an ensemble's models share a split)");
      const auto prepared = other->prepare(test_raw);
      if (prepared.size() != test.size()) throw BadInput("eval: " + model_paths[i] + " predicts other frames than " + model_path);
      members.push_back(other->predict_world(prepared));
    }
    pred_first = pred;
    for (size_t k = 0; k < test.size(); ++k) {
      Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(pred[k].rows(), 3);
      for (const auto& mem : members) mean += mem[k];
      mean /= double(members.size());
      Eigen::VectorXd sq = Eigen::VectorXd::Zero(mean.rows());
      for (const auto& mem : members) sq += (mem[k] - mean).rowwise().squaredNorm();
      spread.push_back((sq / double(members.size())).cwiseSqrt());
      pred[k] = mean;
    }
  }
  // With noise, a reference no method that takes its pose from the noisy keypoints can beat by much: the
  // prediction from the clean keypoints, moved by the rigid motion that best maps the clean keypoints onto the
  // noisy ones. Its rise over the clean error is what the pose's uncertainty alone costs.
  std::vector<Eigen::MatrixXd> posed_clean;
  if (noise > 0) {
    auto clean = m->prepare(clean_raw);
    auto pred_clean = m->predict_world(clean);
    for (const auto& [rat, gs] : guises) model::predict_in_guises(*m, rat, gs, clean_raw, clean, pred_clean);
    std::map<TruthKey, size_t> index;
    for (size_t k = 0; k < clean.size(); ++k) index[{clean[k].session, clean[k].individual, clean[k].frame}] = k;
    for (const auto& p : test) {
      const size_t k = index.at({p.session, p.individual, p.frame});
      const geom::Similarity rigid = geom::umeyama_similarity(observed_rows(clean[k].transform.to_world(clean[k].keypoints), p.observed),
                                                              observed_rows(p.transform.to_world(p.keypoints), p.observed), false);
      posed_clean.push_back(rigid.apply(pred_clean[k]));
    }
  }
  // The ridge baseline in the body frame: fitted on the split's labelled training frames (the rats' own points), λ
  // chosen on its validation frames (or folds of the training frames where it has none).
  const auto& cm0 = m->canonical();
  std::optional<model::RidgeBaseline> ridge;
  if (!train_lab.empty())
    ridge = model::RidgeBaseline::fit(d.keypoint_names, model::ridge_frames(train_lab, cm0.point_names),
                                      model::ridge_frames(val_lab, cm0.point_names));
  // A point the ridge cannot predict (the frame has no tail base or head, or the point no training frame) takes the
  // ARAP initial guess; counted in the report.
  long ridge_fallbacks = 0;
  auto ridge_points = [&](const model::Frame& raw, const Eigen::MatrixXd& initial) {
    Eigen::MatrixXd out = initial;
    const auto r = ridge ? ridge->predict(raw.keypoints, raw.observed) : std::nullopt;
    for (Eigen::Index j = 0; j < out.rows(); ++j)
      if (r && ridge->has_point(static_cast<int>(j))) out.row(j) = r->row(j);
    return out;
  };
  auto ridge_misses = [&](const model::Frame& raw, const std::vector<bool>& mask) {
    const bool framed = ridge && ridge->predict(raw.keypoints, raw.observed).has_value();
    long n = 0;
    for (size_t j = 0; j < mask.size(); ++j) n += mask[j] && (!framed || !ridge->has_point(static_cast<int>(j)));
    return n;
  };

  eval::Evaluation ev;
  ev.title = "RatBodyFormer on " + split_name + " (test)";
  ev.dataset = dir, ev.split = split_name, ev.model = model_path, ev.date = today();
  ev.details.push_back({"backend", be->name()});
  ev.details.push_back({"initial guess of the model", model_ridge ? "ridge in the body frame (the network corrects it; ARAP where the ridge has no prediction)"
                                                                  : "ARAP-deformed canonical surface"});
  ev.details.push_back({"frames", std::to_string(test.size()) + " labelled test frames" +
                                      (skipped ? " (" + std::to_string(skipped) + " skipped: too few keypoints)" : "")});
  if (truth_frames > 0)
    ev.details.push_back({"ground truth", std::to_string(truth_frames) + " frames of rats without beads scored on " +
                                              data::kTruthMarkersFile + " (simulator-only)"});
  const char* kModel = "RatBodyFormer";
  const char* kArap = "ARAP initial guess";
  const char* kTemplate = "template fit (MAMMAL-style)";
  const char* kRidge = "ridge (body frame)";
  const char* kPosedClean = "clean-keypoint prediction, posed by the noisy keypoints";
  const char* kFirst = "RatBodyFormer, the first model alone";
  const char* kOther = gated ? "RatBodyFormer without the novelty gate" : "RatBodyFormer with the novelty gate";
  ev.add_method(kModel);
  if (!pred_other.empty()) ev.add_method(kOther);
  if (!spread.empty()) ev.add_method(kFirst);
  ev.add_method(kArap);
  ev.add_method(kRidge);
  if (noise > 0) ev.add_method(kPosedClean);
  const auto& cm = m->canonical();
  // Without calibration (a lab's keypoints alone) the template is fitted to the keypoints only (no silhouettes).
  const bool with_template = !a.on("no-template-fit");
  if (with_template) ev.add_method(kTemplate);
  if (with_template && !d.calibration)
    ev.details.push_back({"template fit", "keypoints only (the dataset has no calibration.toml, so no silhouettes)"});
  if (noise > 0) ev.details.push_back({"keypoint noise", std::to_string(noise) + " mm per axis (Gaussian)"});
  if (dropout > 0)
    ev.details.push_back({"keypoint dropout", "each observed test keypoint missing with probability " + std::to_string(dropout) + " (" +
                                                   std::to_string(dropped) + " dropped over the test ranges' frames)"});
  if (a.str("smooth-keypoints") != "off") ev.details.push_back({"keypoints smoothed in time", a.str("smooth-keypoints")});
  const model::TemplateFit templ(cm);
  std::vector<std::pair<double, double>> spread_samples;                          // (spread, error) per sample
  std::vector<std::pair<double, double>> frame_spread(test.size(), {0.0, 0.0});  // sums per frame
  std::vector<int> frame_count(test.size(), 0);
  for (size_t k = 0; k < test.size(); ++k) {
    const auto& p = test[k];
    const auto& bp = baseline[k];
    if (bp.frame != p.frame || bp.individual != p.individual) throw std::logic_error("eval: the baseline's frames differ from the model's");
    const auto& base_rat = at_start.count(bp.rat) ? at_start.at(bp.rat) : cm.rats[bp.rat];
    const Eigen::MatrixXd initial = bp.transform.to_world(bp.initial.array().colwise() * base_rat.c_b.array());
    const Eigen::MatrixXd truth = p.transform.to_world(p.target);
    Eigen::MatrixXd fitted;
    // The raw frame of this prepared one (prepare keeps session, individual and frame).
    const auto& raw = *std::find_if(test_raw.begin(), test_raw.end(), [&](const model::Frame& f) {
      return f.session == p.session && f.individual == p.individual && f.frame == p.frame;
    });
    const Eigen::MatrixXd ridged = ridge_points(raw, initial);
    ridge_fallbacks += ridge_misses(raw, p.target_mask);
    if (with_template) {
      fitted = templ.points(templ.fit(raw.keypoints, raw.observed,
                                      d.calibration ? model::frame_silhouettes(dir, *d.calibration, p.session, p.frame)
                                                    : std::vector<model::SilhouetteView>{}));
    }
    for (int j = 0; j < cm.N(); ++j) {
      if (!p.target_mask[j]) continue;
      ev.add(kModel, p.individual, cm.point_names[j], p.frame, (pred[k].row(j) - truth.row(j)).norm());
      ev.add(kArap, p.individual, cm.point_names[j], p.frame, (initial.row(j) - truth.row(j)).norm());
      if (!pred_other.empty()) ev.add(kOther, p.individual, cm.point_names[j], p.frame, (pred_other[k].row(j) - truth.row(j)).norm());
      if (!spread.empty()) {
        ev.add(kFirst, p.individual, cm.point_names[j], p.frame, (pred_first[k].row(j) - truth.row(j)).norm());
        spread_samples.push_back({spread[k](j), (pred[k].row(j) - truth.row(j)).norm()});
        frame_spread[k].first += spread[k](j), frame_spread[k].second += (pred[k].row(j) - truth.row(j)).norm(), ++frame_count[k];
      }
      ev.add(kRidge, p.individual, cm.point_names[j], p.frame, (ridged.row(j) - truth.row(j)).norm());
      if (noise > 0) ev.add(kPosedClean, p.individual, cm.point_names[j], p.frame, (posed_clean[k].row(j) - truth.row(j)).norm());
      if (with_template) ev.add(kTemplate, p.individual, cm.point_names[j], p.frame, (fitted.row(j) - truth.row(j)).norm());
    }
  }
  if (ridge) {
    char b[256];
    std::snprintf(b, sizeof b, "lambda %.3g (chosen on the %s), fitted on %zu labelled training frames; %ld of the test samples "
                  "take the ARAP guess (no body frame or no training frame for the point)", ridge->lambda(),
                  ridge->chosen_on_validation() ? "validation frames" : "training frames' folds", train_lab.size(), ridge_fallbacks);
    ev.details.push_back({"ridge (body frame)", b});
  }
  if (const auto& g = m->novelty_gate()) {
    long full = 0, faded = 0, none = 0;
    for (const auto& p : test) {
      const double w = g->weight(p.novelty_mm);
      (w >= 1 ? full : w > 0 ? faded : none) += 1;
    }
    char b[512];
    std::snprintf(b, sizeof b, "%s (%s); limit %.2f mm (0.9 quantile of the %s' pose novelty, %d training poses); of the %zu test "
                  "frames %ld within %.0f %% of it, %ld between, %ld beyond or not judged", m->gates() ? "applied" : "not applied",
                  gate_origin.c_str(), g->limit_mm, g->limit_from.c_str(), g->novelty.reference_frames(), test.size(), full,
                  100 * g->full_fraction, faded, none);
    ev.details.push_back({m->can_gate() ? "novelty gate" : "pose novelty (no ridge guess: nothing to gate)", b});
  }
  // The train / validation gap: the model and the baselines on (up to --train-frames of) the training frames and on
  // the validation frames of the rats it has met.
  auto score_set = [&](const std::vector<model::Frame>& raw_in, const std::string& label) {
    std::vector<model::Frame> raw;
    for (const auto& f : raw_in)
      if (m->canonical().rat_index(f.individual) >= 0) raw.push_back(f);
    if (raw.empty()) return;
    const auto prepared = m->prepare(raw);
    if (prepared.empty()) return;
    const auto predicted = m->predict_world(prepared);
    const auto arap = model_ridge ? arap_prepare(raw) : prepared;  // the ARAP baseline's b̂ (see above)
    double sm = 0, sa = 0, sr = 0;
    size_t n = 0;
    for (size_t k = 0; k < prepared.size(); ++k) {
      const auto& p = prepared[k];
      const auto& r = *std::find_if(raw.begin(), raw.end(), [&](const model::Frame& f) {
        return f.session == p.session && f.individual == p.individual && f.frame == p.frame;
      });
      const Eigen::MatrixXd initial = arap[k].transform.to_world(arap[k].initial.array().colwise() * m->canonical().rats[p.rat].c_b.array());
      const Eigen::MatrixXd truth = p.transform.to_world(p.target);
      const Eigen::MatrixXd ridged = ridge_points(r, initial);
      for (int j = 0; j < m->canonical().N(); ++j) {
        if (!p.target_mask[j]) continue;
        sm += (predicted[k].row(j) - truth.row(j)).norm();
        sa += (initial.row(j) - truth.row(j)).norm();
        sr += (ridged.row(j) - truth.row(j)).norm();
        ++n;
      }
    }
    if (n == 0) return;
    ev.other_frames.push_back({spread.empty() ? kModel : kFirst, label, sm / double(n), n});  // an ensemble's gap: its first model's
    ev.other_frames.push_back({kArap, label, sa / double(n), n});
    ev.other_frames.push_back({kRidge, label, sr / double(n), n});
  };
  if (gap_frames > 0) {
    std::vector<model::Frame> some;
    const size_t n = std::min<size_t>(train_lab.size(), static_cast<size_t>(gap_frames));
    for (size_t i = 0; i < n; ++i) some.push_back(train_lab[i * train_lab.size() / n]);
    score_set(some, "training (" + std::to_string(n) + " of " + std::to_string(train_lab.size()) + " frames)");
    score_set(val_lab, "validation");
  }
  double rho_points = 0, rho_frames = 0;
  if (!spread.empty()) {
    std::vector<double> fs, fe;
    for (size_t k = 0; k < test.size(); ++k)
      if (frame_count[k]) fs.push_back(frame_spread[k].first / frame_count[k]), fe.push_back(frame_spread[k].second / frame_count[k]);
    std::vector<double> ps, pe;
    for (const auto& [sp, er] : spread_samples) ps.push_back(sp), pe.push_back(er);
    rho_points = eval::spearman(ps, pe), rho_frames = eval::spearman(fs, fe);
    char b[320];
    std::snprintf(b, sizeof b, "%zu models (%s)%s, their mean evaluated; each point's spread (RMS distance of the members from the mean) "
                  "against its error: Spearman %.3f over %zu samples, %.3f over %zu frames (the frame's mean spread against its mean error)",
                  model_paths.size(), model_arg.c_str(), tta_text.c_str(), rho_points, ps.size(), rho_frames, fs.size());
    ev.details.push_back({"ensemble", b});
    ev.model = model_arg;
  }
  const eval::Summary s = eval::write_report(report_dir, ev);
  if (!spread.empty()) {  // the ensemble's predictions with each point's spread, beside the report
    const auto path = (std::filesystem::path(report_dir) / "predictions.csv").string();
    write_file_atomically(path, [&](std::ostream& f) {
      f << "session,frame,individual,point,x,y,z,spread_mm,error_mm\n";
      char line[256];
      for (size_t k = 0; k < test.size(); ++k) {
        const auto& p = test[k];
        const Eigen::MatrixXd truth = p.transform.to_world(p.target);
        for (int j = 0; j < cm.N(); ++j) {
          std::snprintf(line, sizeof line, ",%.3f,%.3f,%.3f,%.3f,", pred[k](j, 0), pred[k](j, 1), pred[k](j, 2), spread[k](j));
          f << p.session << ',' << p.frame << ',' << p.individual << ',' << cm.point_names[j] << line;
          if (p.target_mask[j]) {
            char e[32];
            std::snprintf(e, sizeof e, "%.3f", (pred[k].row(j) - truth.row(j)).norm());
            f << e;
          }
          f << '\n';
        }
      }
    });
    std::printf("eval: ensemble of %zu%s: spread against error, Spearman %.3f (samples), %.3f (frames); wrote %s\n", model_paths.size(),
                tta_text.c_str(), rho_points, rho_frames, path.c_str());
  }
  for (const auto& ms : s.methods)
    std::printf("eval: %-20s mean %.2f mm, median %.2f mm, p90 %.2f mm over %zu points; worst %zu-frame window %.2f mm (%s %lld-%lld), on the model's worst %.2f mm\n",
                ms.name.c_str(), ms.overall.mean, ms.overall.median, ms.overall.p90, ms.overall.count, s.window_frames,
                ms.worst_window.mean, ms.worst_window.rat.c_str(), static_cast<long long>(ms.worst_window.first_frame),
                static_cast<long long>(ms.worst_window.last_frame), ms.on_first_worst_window);
  for (const auto& o : ev.other_frames)
    std::printf("eval: %-20s %s: mean %.2f mm over %zu points\n", o.method.c_str(), o.frames.c_str(), o.mean_mm, o.count);
  const auto path = [&](const char* f) { return (std::filesystem::path(report_dir) / f).string(); };
  std::printf("eval: wrote %s, %s and %s\n", path(eval::kReportMarkdown).c_str(), path(eval::kReportJson).c_str(),
              path(eval::kHistogramPng).c_str());
  return kExitOk;
}

const CommandRegistration registration("eval", {"evaluate a model on a split's test frames, with baselines, into a report", run});

}  // namespace
}  // namespace ratbody::cli
