// ratbody train: train RatBodyFormer on a split of a dataset (docs/model.md).
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <optional>
#include <set>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/dataset_options.hpp"
#include "ratbody/error.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/model/augment.hpp"
#include "ratbody/model/keypoint_dropout.hpp"
#include "ratbody/model/keypoint_noise.hpp"
#include "ratbody/model/observed_keypoints.hpp"
#include "ratbody/model/ridge_baseline.hpp"
#include "ratbody/model/template_canonical.hpp"
#include "ratbody/model/train.hpp"

namespace ratbody::cli {
namespace {

std::string duration(double s) {
  char b[32];
  if (s >= 3600) std::snprintf(b, sizeof b, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
  else if (s >= 60) std::snprintf(b, sizeof b, "%dm%02ds", int(s / 60), int(s) % 60);
  else std::snprintf(b, sizeof b, "%.1fs", s);
  return b;
}

constexpr double kNoLimit = std::numeric_limits<double>::infinity();

int run(const std::vector<std::string>& argv) {
  Args a("train", "Train RatBodyFormer on a split of a dataset (docs/model.md).");
  add_dataset_options(a, "split name in splits.json, e.g. D1-a");
  a.required_option("out", "model file to write (safetensors), when training ends (until then the best epoch is OUT.best); the "
                              "training checkpoint is OUT.train")
      .option("epochs", "40", "epochs")
      .option("batch", "16", "frames per optimiser step")
      .option("lr", "0.0005", "peak learning rate (warm-up, then cosine decay)")
      .option("seed", "1", "seed of the initialisation and the shuffling")
      .option("rat-fit-every", "10", "epochs between rounds that fit each rat's scale and offset parameters (the paper's C, T) to its "
                                     "masks, on the silhouette and position-consistency losses L_s + L_p (0: never)")
      .alias("ct-every", "rat-fit-every")
      .boolean("rat-fit-keypoint-params", true, "the rat-fit rounds also fit the keypoint-side parameters (C_P, T_P) through the network's "
                                                "inputs; --no-rat-fit-keypoint-params: the body-side ones (C_B, T_B) only, the network's output held")
      .alias("ct-keypoint-params", "rat-fit-keypoint-params")
      .option("new-rat-practice", "0", "fraction of the training frames that each epoch enter the network with the C, T a rat it has not met starts from (the met rats' mean T, their size-relative C at the rat's own size) instead of the rat's own: trains it for new rats (D3); in [0, 1]")
      .option("position-consistency-weight", "0.1", "weight of the position-consistency loss L_p, which keeps each point where its "
                                                    "neighbours on the canonical surface put it (the paper's λ_p)")
      .alias("lambda-p", "position-consistency-weight")
      .option("weight-decay", "0.0001", "AdamW's decoupled weight decay")
      .option("average-epochs", "0", "average the network's weights over the last N epochs and keep the average when it validates better than the best epoch (0: the best epoch)")
      .option("width", "64", "network width, d (the compact network by default: 64 wide, 4 heads, 2 + 2 layers, FFN 256, as `ratbody "
                             "experiment` uses; the paper's is --width 128 --heads 8 --layers 3 --hidden 512)")
      .alias("d", "width")
      .option("heads", "4", "attention heads")
      .option("layers", "2", "encoder and decoder layers (each)")
      .option("hidden", "256", "feed-forward hidden width")
      .option("arap-iterations", "10", "ARAP iterations of the initial guess")
      .option("initial-guess", "arap", "arap: the network corrects the ARAP-deformed canonical surface (the paper's); ridge: it corrects a ridge regression from the keypoints in the body frame (fitted on the training frames, λ on the validation frames; ARAP where it has no prediction)")
      .option("augment-noise", "8", "add copies of the training frames with Gaussian keypoint noise up to this sigma (mm)")
      .flag("augment-mirror", "add every training frame mirrored through the body's sagittal plane, left and right keypoints and markers swapped by name (_left/_right, Left/Right, a final L/R); markers without a twin are taken to lie on the midline: only for named skeleton points, not for beads")
      .option("augment-copies", "2", "noisy copies per training frame (sigma k/copies x --augment-noise, k = 1..copies)")
      .option("augment-dropout", "0", "in each noisy copy, drop every observed keypoint with this probability (a detector's misses; at least 3 stay), in [0, 0.9]")
      .flag("no-rotate", "ablation: do not turn frames to face +x (θ = 0; centring and scale stay)")
      .flag("resume", "resume from OUT.train (same options) and end as an uninterrupted run would");
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  backend_name(a);
  const std::string guess = a.str("initial-guess");
  if (guess != "ridge" && guess != "arap") throw BadInput("train: --initial-guess must be ridge or arap, got '" + guess + "'");
  const std::string dir = a.str("data"), split_name = a.str("split"), out = a.str("out");
  auto positive = [&](const char* name, long max) { return static_cast<int>(a.integer_in(name, 1, max)); };
  model::TrainOptions o;
  o.epochs = positive("epochs", 1000000);
  o.batch = positive("batch", 4096);
  o.lr = a.number_in("lr", 0, kNoLimit, Ends::open_low);  // no upper bound: a test drives a training to NaN with 1e30
  o.seed = static_cast<uint64_t>(a.integer_in("seed", 1, 1L << 40));
  o.ct_every = static_cast<int>(a.integer_in("rat-fit-every", 0, 1000000));
  o.lambda_p = a.number_in("position-consistency-weight", 0);
  o.weight_decay = a.number_in("weight-decay", 0, 1, Ends::open_high);
  o.average_epochs = static_cast<int>(a.integer_in("average-epochs", 0, o.epochs));
  o.new_rat_practice = a.number_in("new-rat-practice", 0, 1);
  o.fit.keypoint_params = a.on("rat-fit-keypoint-params");
  o.out = out;
  o.resume = a.on("resume");
  model::ModelConfig mc;
  mc.network.d = positive("width", 4096);
  mc.network.heads = positive("heads", 256);
  mc.network.encoder_layers = mc.network.decoder_layers = positive("layers", 64);
  mc.network.hidden = positive("hidden", 65536);
  mc.network.seed = o.seed;
  mc.arap_iterations = positive("arap-iterations", 1000);
  mc.rotate = !a.on("no-rotate");
  if (mc.network.d % mc.network.heads)
    throw BadInput("train: " + a.spelled("width") + " " + std::to_string(mc.network.d) + " must be a multiple of --heads " +
                   std::to_string(mc.network.heads));

  const data::Dataset d = [&] {
    data::Dataset x = data::read_dataset(dir);
    // Keypoints that no frame observes (a skeleton without eyes) are left out of the model.
    const auto dropped = model::drop_unobserved_keypoints(x);
    if (!dropped.empty()) {
      std::string names;
      for (const auto& n : dropped) names += (names.empty() ? "" : ", ") + n;
      std::printf("train: %s lists keypoints that no frame observes (%s): the model leaves them out and uses the other %zu\n",
                  (dir + "/dataset.json").c_str(), names.c_str(), x.keypoint_names.size());
    }
    return x;
  }();
  const data::Split& split = split_named(d, a);
  const std::string mesh_path = (std::filesystem::path(dir) / "canonical.ply").string();
  const auto all = model::dataset_frames(d);
  const auto train_raw = model::frames_in(all, split.train, true), val_raw = model::frames_in(all, split.val, true);
  std::set<std::string> rats;
  for (const auto& f : train_raw) rats.insert(f.individual);
  // Keypoint-noise augmentation: the targets stay, the keypoints (and so the initial guess) are perturbed.
  const double aug = a.number_in("augment-noise", 0);
  const long copies = a.integer_in("augment-copies", 0, 100);
  const double dropout = a.number_in("augment-dropout", 0, 0.9);
  std::vector<model::Frame> train_all = train_raw;
  if (a.on("augment-mirror")) {
    std::set<std::string> ids;
    for (const auto& f : train_raw)
      for (const auto& [id, x] : f.markers) ids.insert(id);
    size_t twins = 0;
    for (const auto& id : ids) twins += model::mirror_name(id) && ids.count(*model::mirror_name(id));
    for (const auto& f : train_raw)
      if (auto g = model::mirror_frame(f, d.keypoint_names, ids)) train_all.push_back(std::move(*g));
    std::printf("train: %zu mirrored copies added (%zu of %zu marker ids have a left/right twin; the others are taken as midline points)\n",
                train_all.size() - train_raw.size(), twins, ids.size());
  }
  const std::vector<model::Frame> train_base = train_all;
  if (aug > 0 || dropout > 0) {
    std::mt19937_64 rng(o.seed * 7919 + 17);
    std::mt19937_64 drop_rng(o.seed * 104729 + 29);  // its own stream: dropout 0 leaves the noise draws as they were
    for (long k = 1; k <= copies; ++k) {
      std::normal_distribution<double> g(0, aug * double(k) / double(copies));
      for (const auto& f : train_base) {
        model::Frame c = f;
        model::add_keypoint_noise(c, g, rng);
        if (dropout > 0) model::drop_keypoints(c, dropout, 3, drop_rng);
        train_all.push_back(std::move(c));
      }
    }
  }
  std::printf("train: %s split %s: %zu labelled training frames (%zu rats), %zu validation frames\n", dir.c_str(),
              split_name.c_str(), train_raw.size(), rats.size(), val_raw.size());

  auto be = backend_from(a);
  geom::Mesh surface;
  if (std::filesystem::exists(mesh_path)) {
    surface = geom::read_mesh(mesh_path);
  } else {
    // No canonical.ply (a lab's own capture, usually): the shipped rat template fitted to a reference frame.
    auto t = model::template_canonical(d, all, {rats.begin(), rats.end()});
    std::printf("train: no %s: S̃ is the rat template in the reference pose, fitted to %s's reference frame (%s frame %d: "
                "%d keypoints, %d beads, scale %.3f, %.1f mm keypoint residual after the similarity)\n",
                mesh_path.c_str(), t.individual.c_str(), t.session.c_str(), t.frame, t.keypoints_used, t.markers_used, t.scale,
                t.similarity_residual_mm);
    surface = std::move(t.surface);
  }
  auto canonical = model::build_canonical(d, all, surface, {rats.begin(), rats.end()});
  std::printf("train: canonical surface %d vertices, %d keypoints, %d surface points, 1 unit = %.1f mm\n",
              canonical.surface.num_vertices(), canonical.K(), canonical.N(), canonical.unit_mm);
  std::optional<model::RidgeBaseline> ridge;
  if (guess == "ridge") {
    ridge = model::RidgeBaseline::fit(d.keypoint_names, model::ridge_frames(train_raw, canonical.point_names),
                                      model::ridge_frames(val_raw, canonical.point_names));
    std::printf("train: initial guess: ridge in the body frame, lambda %.3g (chosen on the %s: %.2f mm mean L2)\n", ridge->lambda(),
                ridge->chosen_on_validation() ? "validation frames" : "training frames' folds", ridge->selection_error_mm());
  }
  model::RatBodyFormer m(*be, std::move(canonical), mc);
  m.set_ridge(std::move(ridge));
  int skipped = 0, skipped_val = 0;
  const auto train_frames = m.prepare(train_all, &skipped);
  if (aug > 0 || dropout > 0)
    std::printf("train: %zu noisy copies added (sigma up to %.1f mm, keypoint dropout %.2f)\n", train_all.size() - train_base.size(),
                aug, dropout);
  // Validation frames of rats the model has no parameters for cannot be scored during training.
  std::vector<model::Frame> val_known;
  for (const auto& f : val_raw)
    if (m.canonical().rat_index(f.individual) >= 0) val_known.push_back(f);
  const auto val_frames = m.prepare(val_known, &skipped_val);
  if (skipped + skipped_val) std::printf("train: %d frames skipped (fewer than 3 keypoints or no heading)\n", skipped + skipped_val);
  // The training poses and the novelty limit, kept in the model (RatBodyFormer::NoveltyGate): predict flags frames
  // beyond it, and `--novelty-gate` there and in eval fades the correction of a ridge guess out.
  std::optional<model::NoveltyGate> gate;
  try {
    gate = model::NoveltyGate::fit(d.keypoint_names, train_raw, val_raw);
  } catch (const InputError& e) {  // keypoints without a body frame (no tail base or head): a model without it
    std::printf("train: no pose novelty kept: %s\n", e.what());
  }
  if (gate) {
    m.set_novelty_gate(std::move(gate));
    const auto& g = *m.novelty_gate();
    std::printf("train: pose novelty: %d training poses kept; a frame is novel beyond %.2f mm (0.9 quantile of the %s' novelty)\n",
                g.novelty.reference_frames(), g.limit_mm, g.limit_from.c_str());
  }
  o.dataset_dir = dir;
  o.calibration = d.calibration ? &*d.calibration : nullptr;
  const auto init = model::evaluate_frames(m, val_frames);
  if (init.points) std::printf("train: validation, %s initial guess alone: %.2f mm mean L2\n", guess == "ridge" ? "ridge" : "ARAP", init.initial_mm);
  if (o.new_rat_practice > 0)
    std::printf("train: new-rat practice: each epoch %.0f %% of the frames enter with the C, T a new rat starts from\n",
                100 * o.new_rat_practice);
  auto result = model::train(m, train_frames, val_frames, o, [](const model::EpochReport& r) {
    std::printf("epoch %d/%d  L3D %.2f mm  Lp %.2f mm  ", r.epoch, r.epochs, r.train_l3d_mm, r.train_lp_mm);
    if (r.val_mm >= 0) std::printf("val %.2f mm (best %.2f @%d)  ", r.val_mm, r.best_val_mm, r.best_epoch);
    if (r.fitted) std::printf("[C,T: L_s %.2f -> %.2f px]  ", r.fit_silhouette_before, r.fit_silhouette_after);
    std::printf("lr %.2g  %s/epoch  left %s\n", r.lr, duration(r.seconds).c_str(), duration(r.eta_seconds).c_str());
    std::fflush(stdout);
  });
  if (result.average_val_mm >= 0)
    std::printf("train: weights averaged over the last %d epochs: validation %.2f mm (best epoch %.2f): kept %s\n",
                o.average_epochs, result.average_val_mm, result.best_val_mm, result.kept_average ? "the average" : "the best epoch");
  else if (o.average_epochs > 0)
    std::printf("train: weights averaged over the last %d epochs (no validation frames: the average is kept)\n", o.average_epochs);
  if (result.kept_average)
    std::printf("train: wrote %s (the averaged weights)\n", out.c_str());
  else if (result.best_val_mm >= 0)
    std::printf("train: best validation %.2f mm at epoch %d; wrote %s\n", result.best_val_mm, result.best_epoch, out.c_str());
  else  // a split without validation frames (D3): the last epoch is kept
    std::printf("train: no validation frames, kept the last epoch (%d); wrote %s\n", result.best_epoch, out.c_str());
  return kExitOk;
}

const CommandRegistration registration("train", {"train RatBodyFormer on a dataset split", run});

}  // namespace
}  // namespace ratbody::cli
