// Semi-automatic annotation on the simulated small preset: a tiny model trained on the manual frames of D1-a
// labels the unlabelled beads of its train_semi_auto frames. The simulator knows which marker
// each anonymous bead is: the session is simulated again here through the simulator's own API (same
// individual, same behaviour sequence, noiseless marker positions), and each bead's true id is the marker
// whose true position it lies on. The reproduction is checked on the manual frames, whose ids are written.
// `ratbody annotate` writes a whole dataset that reads back and trains; bad paths exit 2 and write nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "ratbody/capture/semi_auto.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/train.hpp"
#include "ratbody/sim/simulate.hpp"
#include "sim/behaviour.hpp"
#include "sim/individual.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 240;  // per session: the small preset's
constexpr uint64_t kSeed = 1;

struct Data {
  std::string dir, model_path, initial_path;  // trained; untrained (= the ARAP initial guess)
  data::Dataset d;
};

// A simulated small-preset dataset of `frames` per session and a tiny model trained on D1-a's manual frames
// for `epochs` (made once per test binary). The first 2 s of the preset's sessions stay near the reference
// pose (the ARAP initial guess alone is about 2 mm off there), so the labelling is judged on the whole 4 s.
const Data& data(int frames, int epochs) {
  static std::map<int, Data> cache;
  if (auto it = cache.find(frames); it != cache.end()) return it->second;
  Data x;
  x.dir = test::temp_path("semi_small_" + std::to_string(frames));
  sim::SimulateOptions so;
  so.out = x.dir, so.frames = frames, so.seed = kSeed;
  sim::simulate(so);
  x.d = data::read_dataset(x.dir);
  const auto all = model::dataset_frames(x.d);
  const auto& s = x.d.splits.at("D1-a");
  const auto train = model::frames_in(all, s.train, true);
  std::set<std::string> rats;
  for (const auto& f : train) rats.insert(f.individual);
  auto cm = model::build_canonical(x.d, all, geom::read_mesh(x.dir + "/canonical.ply"), {rats.begin(), rats.end()});
  model::ModelConfig c;
  c.network.d = 32, c.network.heads = 4, c.network.hidden = 64, c.network.encoder_layers = 1, c.network.decoder_layers = 1;
  c.arap_iterations = 5;
  auto be = test::vk_backend();
  model::RatBodyFormer m(*be, std::move(cm), c);
  x.initial_path = test::temp_path("semi_initial_" + std::to_string(frames) + ".safetensors");
  model::save_checkpoint(x.initial_path, m);
  model::TrainOptions o;
  o.epochs = epochs, o.batch = 8, o.lr = 2e-3, o.ct_every = 0;
  x.model_path = test::temp_path("semi_" + std::to_string(frames) + ".safetensors");
  o.out = x.model_path;
  model::train(m, m.prepare(train), {}, o);
  return cache.emplace(frames, std::move(x)).first->second;
}

// The simulator's per-rat seeds (src/sim/simulate.cpp, mix); a change there shows as the manual-frame check
// below failing, not as a silently wrong truth.
uint64_t mix(uint64_t seed, uint64_t k) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ull + k * 0xBF58476D1CE4E5B9ull + 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// True (noiseless) marker positions of the 7 week rat's session, per frame and id.
std::vector<std::map<std::string, Eigen::Vector3d>> true_markers_7w() {
  const int age = 7;
  const sim::Individual ind = sim::make_individual(age, sim::paper_marker_count(age), mix(kSeed, 10 + age));
  sim::SequenceOptions so;
  so.frames = kFrames;
  so.seed = mix(kSeed, 100 + age);
  const sim::Sequence seq = sim::make_sequence(ind, so);
  std::vector<std::map<std::string, Eigen::Vector3d>> out;
  for (const auto& f : seq.frames) {
    const sim::Surface s = sim::pose_surface(ind, f.pose, f.t);
    auto& m = out.emplace_back();
    for (const auto& mk : ind.markers) m[mk.id] = sim::marker_position(ind, mk, s.vertices);
  }
  return out;
}

// How the labels of `out` compare with the truth over D1-a's train_semi_auto beads of the 7 week rat; checks
// on the way that only those rows changed and that manual rows are as they were.
struct Score {
  long considered = 0, labelled = 0, correct = 0, clear = 0, labelled_clear = 0, correct_clear = 0;
  double coverage() const { return double(labelled) / double(considered); }
  double accuracy() const { return double(correct) / double(labelled); }
  void print(const char* what, const capture::SemiAutoReport& r) const {
    std::printf("%s: %ld of %ld unlabelled beads labelled (%.1f %%), %ld correct (%.2f %%); clear truth: %ld of %ld correct; "
                "%ld beyond the gate, %ld ambiguous; mean %.2f mm from the prediction\n",
                what, labelled, considered, 100 * coverage(), correct, 100 * accuracy(), correct_clear, labelled_clear,
                r.beyond_gate, r.ambiguous, r.mean_match_mm);
  }
};

Score score(const data::Dataset& in, const data::Dataset& out, const std::vector<std::map<std::string, Eigen::Vector3d>>& truth) {
  Score s;
  EXPECT_EQ(out.markers.size(), in.markers.size());
  if (out.markers.size() != in.markers.size()) return s;
  const auto& ranges = in.splits.at("D1-a").train_semi_auto;
  for (size_t i = 0; i < out.markers.size(); ++i) {
    const auto &a = in.markers[i], &b = out.markers[i];
    EXPECT_EQ(std::tie(a.session, a.frame, a.individual, a.x, a.y, a.z), std::tie(b.session, b.frame, b.individual, b.x, b.y, b.z));
    if (a.label != "unlabelled") {
      EXPECT_EQ(std::tie(a.label, a.marker), std::tie(b.label, b.marker)) << "row " << i << " was " << a.label;
      continue;
    }
    bool in_range = false;
    for (const auto& r : ranges) in_range |= r.session == a.session && a.frame >= r.first && a.frame <= r.last;
    if (!in_range || a.individual != "rat_7w") {
      EXPECT_EQ(b.label, "unlabelled") << "row " << i << " is outside D1-a's train_semi_auto frames";
      continue;
    }
    ++s.considered;
    // The true id: the marker whose true place the bead lies nearest.
    const Eigen::Vector3d p(a.x, a.y, a.z);
    std::string id;
    double d1 = 1e9, d2 = 1e9;
    for (const auto& [name, q] : truth.at(a.frame)) {
      const double d = (q - p).norm();
      if (d < d1) d2 = d1, d1 = d, id = name;
      else if (d < d2) d2 = d;
    }
    const bool clear = d1 < 4.0 && d2 > d1 + 1.0;
    s.clear += clear;
    if (b.label == "unlabelled") {
      EXPECT_TRUE(b.marker.empty());
      continue;
    }
    EXPECT_EQ(b.label, "semi_auto");
    ++s.labelled;
    s.correct += b.marker == id;
    s.labelled_clear += clear;
    s.correct_clear += clear && b.marker == id;
  }
  return s;
}

TEST(CaptureSemiAuto, labels_most_unlabelled_beads_correctly_and_leaves_manual_rows_alone) {
  const Data& x = data(kFrames, 30);
  const auto truth = true_markers_7w();
  ASSERT_EQ(truth.size(), size_t(kFrames));

  // The reproduction is the simulator's: every manual bead lies on the true place of its id (1 mm noise).
  int manual = 0, manual_far = 0;
  for (const auto& r : x.d.markers)
    if (r.individual == "rat_7w" && r.label == "manual") {
      ++manual;
      manual_far += (truth.at(r.frame).at(r.marker) - Eigen::Vector3d(r.x, r.y, r.z)).norm() > 4.0;
    }
  ASSERT_GT(manual, 500);
  ASSERT_LE(manual_far, manual / 100) << "the re-simulated session is not the dataset's (simulator seeds changed?)";

  auto be = test::vk_backend();
  auto m = model::load_checkpoint(x.model_path, *be);
  // Predicted once, labelled with and without the margin (the command runs annotate_semi_auto: both steps).
  const auto predicted = capture::predict_unlabelled(*m, x.d, "D1-a");
  capture::SemiAutoReport rep;
  const data::Dataset out = capture::label_from_predictions(x.d, "D1-a", predicted, {}, &rep);
  const Score s = score(x.d, out, truth);
  ASSERT_GT(s.considered, 5000);
  EXPECT_EQ(s.labelled, rep.labelled);
  EXPECT_EQ(s.considered, rep.beads);
  EXPECT_EQ(rep.beads, rep.labelled + rep.beyond_gate + rep.ambiguous);
  s.print("trained model, default gate and margin", rep);
  // The truth is clear (the bead's nearest true marker more than 1 mm nearer than the next) for nearly every
  // bead; a few simulated beads sit within 2-4 mm of another (closer than a bead's 5.5 mm).
  EXPECT_GE(s.clear, s.considered * 97 / 100);
  // Measured: 95.1 % labelled, 99.8 % of them correctly (tiny model, 30 epochs, 2.5 mm test error).
  EXPECT_GE(s.coverage(), 0.85);
  EXPECT_GE(s.accuracy(), 0.98);

  // Without the margin: more beads labelled, a larger share wrongly.
  capture::SemiAutoOptions no_margin;
  no_margin.margin_mm = 0;
  capture::SemiAutoReport rep0;
  const Score s0 = score(x.d, capture::label_from_predictions(x.d, "D1-a", predicted, no_margin, &rep0), truth);
  s0.print("trained model, no margin", rep0);
  EXPECT_GE(rep0.labelled, rep.labelled);
  EXPECT_EQ(rep0.ambiguous, 0);
  EXPECT_LE(s0.accuracy(), s.accuracy());

  // The untrained model (the ARAP initial guess, about 15 mm off): the gate leaves most beads unlabelled, and
  // the margin takes out most of the wrong labels among the rest (measured 68 % correct without, 85 % with).
  auto m_init = model::load_checkpoint(x.initial_path, *be);
  const auto initial = capture::predict_unlabelled(*m_init, x.d, "D1-a");
  capture::SemiAutoReport rep_i, rep_i0;
  const Score si = score(x.d, capture::label_from_predictions(x.d, "D1-a", initial, {}, &rep_i), truth);
  const Score si0 = score(x.d, capture::label_from_predictions(x.d, "D1-a", initial, no_margin, &rep_i0), truth);
  si.print("initial guess, default gate and margin", rep_i);
  si0.print("initial guess, no margin", rep_i0);
  EXPECT_GT(rep_i.beyond_gate, rep.beyond_gate);
  EXPECT_GT(si.accuracy(), si0.accuracy() + 0.05);
  EXPECT_LT(si.accuracy(), s.accuracy());

  // A split without train_semi_auto ranges, or none at all, is an error.
  EXPECT_NE(test::error_of([&] { capture::annotate_semi_auto(*m, x.d, "nope", {}); }).find("nope"), std::string::npos);
  data::Dataset no_ranges = x.d;
  no_ranges.splits["D1-a"].train_semi_auto.clear();
  EXPECT_NE(test::error_of([&] { capture::annotate_semi_auto(*m, no_ranges, "D1-a", {}); }).find("train_semi_auto"),
            std::string::npos);
}

TEST(CaptureSemiAuto, annotate_command_writes_a_whole_dataset_that_reads_back_and_bad_paths_write_nothing) {
  const Data& x = data(120, 3);  // the command's plumbing: a shorter dataset, a model barely trained
  const std::string out = test::temp_path("semi_out");
  const auto r = test::run_cli("annotate --model " + x.model_path + " --data " + x.dir + " --split D1-a --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("labelled semi_auto"), std::string::npos) << r.out;
  const data::Dataset d2 = data::read_dataset(out);
  ASSERT_EQ(d2.markers.size(), x.d.markers.size());
  long semi = 0;
  for (size_t i = 0; i < d2.markers.size(); ++i) {
    semi += d2.markers[i].label == "semi_auto";
    if (x.d.markers[i].label == "manual") {
      EXPECT_EQ(d2.markers[i].marker, x.d.markers[i].marker);
    }
  }
  EXPECT_GT(semi, 500);
  // Untouched files are DIR's bytes; masks are DIR's, through a link.
  for (const char* f : {"dataset.json", "individuals.csv", "keypoints.csv", "splits.json", "calibration.toml", "canonical.ply"})
    EXPECT_EQ(test::read_file(fs::path(out) / f), test::read_file(fs::path(x.dir) / f)) << f;
  EXPECT_TRUE(fs::is_symlink(fs::path(out) / "masks"));
  const std::string mask = data::frame_image_path(out, "masks", "s07w", "cam00", 5);
  EXPECT_EQ(test::read_file(mask), test::read_file(data::frame_image_path(x.dir, "masks", "s07w", "cam00", 5)));
  EXPECT_GT(test::read_file(mask).size(), 10u);
  // Training reads the semi-automatic rows as labels: many more labelled training frames.
  const auto& tr = d2.splits.at("D1-a").train;
  EXPECT_GT(model::frames_in(model::dataset_frames(d2), tr, true).size(),
            2 * model::frames_in(model::dataset_frames(x.d), tr, true).size());
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".semi_out.tmp"), std::string::npos) << "temporary folder left behind";

  // Bad input: exit 2, a message naming the file, nothing written.
  const std::string bad = test::temp_path("semi_bad");
  auto e = test::run_cli("annotate --model " + test::temp_path("missing.safetensors") + " --data " + x.dir + " --split D1-a --out " + bad);
  EXPECT_EQ(e.code, 2) << e.out;
  EXPECT_NE(e.out.find("missing.safetensors"), std::string::npos) << e.out;
  EXPECT_FALSE(fs::exists(bad));
  e = test::run_cli("annotate --model " + x.model_path + " --data " + test::temp_path("no_such_data") + " --split D1-a --out " + bad);
  EXPECT_EQ(e.code, 2) << e.out;
  EXPECT_NE(e.out.find("no_such_data"), std::string::npos) << e.out;
  EXPECT_FALSE(fs::exists(bad));
  e = test::run_cli("annotate --model " + x.model_path + " --data " + x.dir + " --split nope --out " + bad);
  EXPECT_EQ(e.code, 2) << e.out;
  EXPECT_NE(e.out.find("nope"), std::string::npos) << e.out;
  EXPECT_FALSE(fs::exists(bad));
  e = test::run_cli("annotate --model " + x.model_path + " --data " + x.dir + " --split D1-a --out " + out);
  EXPECT_EQ(e.code, 2) << "an existing dataset is not overwritten: " << e.out;
  e = test::run_cli("annotate --model " + x.model_path + " --data " + x.dir + " --split D1-a --gate -1 --out " + bad);
  EXPECT_EQ(e.code, 2) << e.out;
  EXPECT_NE(e.out.find("--gate"), std::string::npos) << e.out;
  e = test::run_cli("annotate --help");
  EXPECT_EQ(e.code, 0);
  EXPECT_NE(e.out.find("--gate"), std::string::npos);
  EXPECT_NE(e.out.find("(default: 8)"), std::string::npos) << e.out;
  EXPECT_FALSE(fs::exists(bad));
}

}  // namespace
}  // namespace ratbody
