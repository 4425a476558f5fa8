// Killed runs of the commands that write what users keep (issue 22 item 3): `simulate`, `predict`, `eval`,
// `annotate`, `import` and `experiment` SIGKILLed at seeded times leave no file under a final name that is not the finished run's: every
// file found under the output's final names after a kill holds the bytes the uninterrupted run writes there
// (names being staged, OUT.partial, .predict.partial/, NAME.tmp, .OUT.tmp-PID, are not final and are counted).
// Each command runs once whole, into the same path, for the reference bytes, its duration and when it starts to
// write; 4 kills each, at times drawn from a seed per command (kill_and_check).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "support/files.hpp"
#include "ratbody/io/keypoints.hpp"
#include "support/killed_run.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using test::KillPlan;

constexpr int kKills = 4;  // per command: 2 at seeded times of the run, 2 into its writing

// A name that is being staged, not a final one.
bool staged(const fs::path& rel) {
  for (const auto& part : rel) {
    const std::string s = part.string();
    if (s.find(".partial") != std::string::npos || s.find(".tmp") != std::string::npos) return true;
  }
  return false;
}

// Every regular file under `dir` (symbolic links not followed), by its path relative to `parent`.
std::map<std::string, std::string> files_under(const fs::path& dir, const fs::path& parent) {
  std::map<std::string, std::string> out;
  if (!fs::exists(dir)) return out;
  if (fs::is_regular_file(dir)) {
    out[fs::relative(dir, parent).string()] = test::read_file(dir);
    return out;
  }
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && !e.is_symlink()) out[fs::relative(e.path(), parent).string()] = test::read_file(e.path());
  return out;
}

struct Inputs {
  std::string data, model;
};

// A simulated dataset (the small preset, 48 frames a session) and a tiny model trained on it for one epoch.
const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs x;
    x.data = test::temp_path("killcmd_data");
    x.model = test::temp_path("killcmd_model.safetensors");
    EXPECT_EQ(test::run_and_kill("simulate --out " + x.data + " --frames 48", {}).code, 0);
    const auto t = test::run_and_kill("train --data " + x.data + " --split D1-a --out " + x.model +
                                          " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0",
                                      {});
    EXPECT_EQ(t.code, 0) << t.out;
    return x;
  }();
  return in;
}

// Runs `args` (which writes OUT, the path `out`) once whole, then kills it kKills times, each into a clean place:
// half at seeded times within 5-90 % of the whole run, half at seeded times after a file first appeared beside OUT
// or under it (the writing: into a staged folder, a temporary, the output), within 90 % of the time the whole run
// wrote for (a run that ends first is not killed; at least half must be). After each
// kill, every file under OUT's final names must be the whole run's.
void kill_and_check(const std::string& name, const std::string& args_with_out, const std::string& out, uint64_t seed) {
  const fs::path place = fs::path(out).parent_path();
  auto clean = [&] {
    for (const auto& e : fs::directory_iterator(place)) fs::remove_all(e.path());
  };
  fs::create_directories(place);
  clean();
  const auto whole = test::run_and_kill(args_with_out, {}, place.string());
  ASSERT_EQ(whole.code, 0) << whole.out;
  ASSERT_GE(whole.first_entry_s, 0) << name;
  const auto reference = files_under(place, place);
  size_t final_files = 0;
  for (const auto& [rel, bytes] : reference) final_files += !staged(rel);
  ASSERT_GT(final_files, 0u) << name << " wrote nothing under " << out;
  for (const auto& [rel, bytes] : reference) EXPECT_FALSE(staged(rel)) << name << " left " << rel << " after a whole run";

  std::mt19937_64 rng(seed);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  const double writing = whole.seconds - whole.first_entry_s;
  int kills = 0, staged_left = 0, final_left = 0;
  std::string times;
  for (int k = 0; k < kKills; ++k) {
    clean();
    const bool in_writing = k % 2 == 1;
    const double t = in_writing ? uniform(0, 0.9 * writing) : uniform(0.05, 0.9) * whole.seconds;
    const auto r = test::run_and_kill(args_with_out, in_writing ? KillPlan::after_first_entry(t) : KillPlan::at(t), place.string());
    if (!r.killed) {
      EXPECT_EQ(r.code, 0) << r.out;
      continue;
    }
    ++kills;
    char b[64];
    std::snprintf(b, sizeof b, "%s%.3f s%s", times.empty() ? "" : ", ", t, in_writing ? " into the writing" : "");
    times += b;
    for (const auto& [rel, bytes] : files_under(place, place)) {
      if (staged(rel)) {
        ++staged_left;
        continue;
      }
      ++final_left;
      auto it = reference.find(rel);
      ASSERT_TRUE(it != reference.end()) << name << " killed at " << t << " s left " << rel << ", which a whole run does not write";
      EXPECT_TRUE(it->second == bytes) << name << " killed at " << t << " s left " << rel << " (" << bytes.size()
                                       << " bytes) unlike the whole run's (" << it->second.size() << " bytes)";
    }
  }
  std::printf("%s (%.1f s whole, writing from %.2f s, %zu files): killed %d times at %s; left %d whole files under final "
              "names, %d staged\n",
              name.c_str(), whole.seconds, whole.first_entry_s, final_files, kills, times.c_str(), final_left, staged_left);
  EXPECT_GE(kills, kKills / 2) << name << " ended before most of its kills";
}

TEST(ReliabilityKillCommands, simulate_killed_leaves_no_dataset_that_is_not_whole) {
  const std::string out = test::temp_path("killcmd_simulate/data");
  kill_and_check("simulate", "simulate --out " + out + " --frames 24", out, 22);
  // The next run replaces what a killed one staged.
  const auto r = test::run_and_kill("simulate --out " + out + " --frames 24", KillPlan::at(0.5));  // early: while it stages
  if (r.killed) {
    const auto again = test::run_and_kill("simulate --out " + out + " --frames 24", {});
    ASSERT_EQ(again.code, 0) << again.out;
  }
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_TRUE(fs::exists(out + "/dataset.json"));
}

// Simulating into a folder that holds files: the dataset's entries are replaced whole (no stale masks of a longer
// run stay), the folder's other files are kept.
TEST(ReliabilityKillCommands, simulate_into_a_folder_with_files_replaces_the_dataset_and_keeps_the_rest) {
  const std::string out = test::temp_path("killcmd_simulate_into");
  fs::create_directories(out + "/masks/s07w");
  const std::string notes = test::write_text("killcmd_simulate_into/notes.txt", "mine\n");
  test::write_text("killcmd_simulate_into/masks/s07w/stale.png", "old");
  const auto r = test::run_and_kill("simulate --out " + out + " --frames 12", {});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(test::read_file(notes), "mine\n");
  EXPECT_FALSE(fs::exists(out + "/masks/s07w/stale.png"));
  EXPECT_TRUE(fs::exists(out + "/dataset.json"));
  EXPECT_TRUE(fs::is_directory(out + "/masks/s07w"));
  EXPECT_FALSE(fs::exists(out + ".partial"));
}

// One test for the three that need the model (ctest runs each test in a process of its own, which would make the
// dataset and the model again for each).
TEST(ReliabilityKillCommands, predict_eval_and_annotate_killed_leave_no_output_that_is_not_whole) {
  const std::string predicted = test::temp_path("killcmd_predict/out");
  kill_and_check("predict",
                 "predict --model " + inputs().model + " --keypoints " + inputs().data +
                     " --session s07w --individual rat_7w --frames 0:24 --meshes --out " + predicted,
                 predicted, 23);
  const std::string report = test::temp_path("killcmd_eval/report");
  kill_and_check("eval", "eval --model " + inputs().model + " --data " + inputs().data + " --split D1-a --tto-steps 5 --report " + report,
                 report, 24);
  const std::string labelled = test::temp_path("killcmd_annotate/labelled");
  const std::string annotate = "annotate --model " + inputs().model + " --data " + inputs().data + " --split D1-a --out " + labelled;
  kill_and_check("annotate", annotate, labelled, 25);
  // What a kill leaves is the folder being made, .labelled.tmp-PID: the next run removes those of processes that are
  // gone, and keeps a live process's (another annotate making the same OUT).
  fs::remove_all(labelled);
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const fs::path stale = fs::path(labelled).parent_path() / (".labelled.tmp-" + std::to_string(dead));
  const fs::path live = fs::path(labelled).parent_path() / (".labelled.tmp-" + std::to_string(getpid()));
  for (const auto& d : {stale, live}) {
    fs::create_directories(d);
    std::ofstream(d / "markers.csv") << "half";
  }
  const auto r = test::run_and_kill(annotate, {});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(stale)) << "a dead run's staging folder is left";
  EXPECT_TRUE(fs::exists(live / "markers.csv")) << "a live process's staging folder was removed";
  EXPECT_TRUE(fs::exists(fs::path(labelled) / "markers.csv"));
}

// An Anipose file of `frames` frames of a walking rat, every keypoint observed (2 MB for 12000: about 1 s to import).
std::string walking_rat_csv(int frames) {
  static const float rat[10][3] = {{100, 0, 40}, {85, 10, 50}, {85, -10, 50}, {70, 15, 55}, {70, -15, 55},
                                   {60, 20, 2},  {55, -20, 0}, {-30, 25, 1},  {-35, -25, 3}, {-70, 0, 30}};
  std::ostringstream os;
  for (const char* k : io::kModelKeypoints) os << k << "_x," << k << "_y," << k << "_z,";
  os << "fnum\n";
  for (int f = 0; f < frames; ++f) {
    for (const auto& p : rat) os << p[0] + 0.01 * f << "," << p[1] << "," << p[2] << ",";
    os << f << "\n";
  }
  return os.str();
}

// import stages the dataset in OUT.partial and renames it onto OUT when it has read it back: a kill leaves no OUT
// (or the whole one). It does not remove a stage it finds (the name carries no process id, so a live import's
// cannot be told from a dead one's): the next run refuses, exit 2, naming it.
TEST(ReliabilityKillCommands, import_killed_leaves_no_dataset_and_the_next_run_names_its_stage) {
  std::string map = R"({"format": "ratbody-keypoint-map", "version": 1, "keypoints": {)";
  for (size_t k = 0; k < io::kModelKeypoints.size(); ++k)
    map += std::string(k ? ", " : "") + "\"" + io::kModelKeypoints[k] + "\": \"" + io::kModelKeypoints[k] + "\"";
  const std::string map_path = test::write_text("killcmd_import_map.json", map + "}}");
  const std::string csv = test::write_text("killcmd_import_rat.csv", walking_rat_csv(12000));
  const std::string out = test::temp_path("killcmd_import/ds");
  const std::string args = "import --keypoints " + csv + " --map " + map_path + " --fps 30 --age-weeks 8 --out " + out;
  kill_and_check("import", args, out, 26);

  fs::remove_all(out);
  fs::remove_all(out + ".partial");
  const auto killed = test::run_and_kill(args, KillPlan::after_first_entry(0.05), fs::path(out).parent_path().string());
  ASSERT_TRUE(killed.killed) << "import ended within 50 ms of its first file: " << killed.out;
  ASSERT_FALSE(fs::exists(out)) << "a dataset stands under OUT after a kill 50 ms into the writing";
  if (fs::exists(out + ".partial")) {
    const auto next = test::run_and_kill(args, {});
    EXPECT_EQ(next.code, 2) << next.out;
    EXPECT_NE(next.out.find(out + ".partial exists (a failed import?); remove it first"), std::string::npos) << next.out;
    EXPECT_FALSE(fs::exists(out));
    fs::remove_all(out + ".partial");
  }
  const auto again = test::run_and_kill(args, {});
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_TRUE(fs::exists(out + "/dataset.json"));
}

// experiment's result is OUT/RESULTS.md, written last (write_file_atomically); the models and reports it makes on
// the way are each written whole by train and eval. Run into a folder that holds an earlier run's RESULTS.md and
// killed as its last step begins, it leaves no RESULTS.md: the earlier one is removed when it starts. Run again into an empty folder and killed a seeded delay into its last training, every model and report it left under
// a final name is that first run's bytes (the runs are deterministic); train's OUT.best and OUT.train (its
// best-so-far and checkpoint) are not final names.
TEST(ReliabilityKillCommands, experiment_killed_leaves_no_results_and_only_whole_models_and_reports) {
  const std::string data = test::temp_path("killcmd_experiment_data");
  ASSERT_EQ(test::run_and_kill("simulate --out " + data + " --frames 24", {}).code, 0);
  const std::string out = test::temp_path("killcmd_experiment/out");
  const std::string args = "experiment paper --data " + data + " --splits D1-a --epochs 1 --out " + out;
  fs::create_directories(out);
  test::write_text("killcmd_experiment/out/RESULTS.md", "# an earlier run's results\n");
  // Killed as its last step (the ablation's eval) begins. (Not inside RESULTS.md's write: at about 3 kB it fits in a
  // FIFO's one-page buffer, so killed_run.hpp cannot hold that write; write_file_atomically's own tests cover it.)
  const std::string last_step = "== ratbody eval --model " + out + "/D1-a_no_rotate.safetensors";
  const auto last_write = test::run_and_kill(args, KillPlan::after(last_step, 0));
  ASSERT_TRUE(last_write.killed) << "ended before its last step: " << last_write.out;
  EXPECT_FALSE(fs::exists(out + "/RESULTS.md")) << "RESULTS.md stands after a kill at the last step";
  auto not_final = [](const std::string& rel) {
    return staged(rel) || rel.ends_with(".safetensors.best") || rel.ends_with(".safetensors.train");
  };
  std::map<std::string, std::string> reference;  // the models and reports of the run killed at its last step
  for (const auto& [rel, bytes] : files_under(out, out))
    if (!not_final(rel)) reference[rel] = bytes;
  ASSERT_GE(reference.size(), 10u) << "the models and reports were not all written before RESULTS.md";

  fs::remove_all(out);
  // Killed a seeded delay into its last training (the ablation's, after the D1-a model and its 7 reports: a point
  // fixed by the run's own events, not by the machine's speed, as a time from the start would be).
  std::mt19937_64 rng(27);
  const double t = std::uniform_real_distribution<double>(0, 0.5)(rng);
  const std::string last_training = "== ratbody train --data " + data + " --split D1-a --out " + out + "/D1-a_no_rotate.safetensors";
  const auto at = test::run_and_kill(args, KillPlan::after(last_training, t));
  ASSERT_TRUE(at.killed) << "ended " << t << " s after its last training began: " << at.out;
  EXPECT_FALSE(fs::exists(out + "/RESULTS.md")) << "RESULTS.md stands after a kill " << t << " s into the last training";
  int whole_files = 0, other = 0;
  for (const auto& [rel, bytes] : files_under(out, out)) {
    if (not_final(rel)) {
      ++other;
      continue;
    }
    ++whole_files;
    auto it = reference.find(rel);
    ASSERT_TRUE(it != reference.end()) << "killed " << t << " s into the last training, left " << rel << ", which a run does not write";
    EXPECT_TRUE(it->second == bytes) << "killed " << t << " s into the last training: " << rel << " (" << bytes.size()
                                     << " bytes) is not the other run's (" << it->second.size() << " bytes)";
  }
  std::printf("experiment killed as its last step began (%.1f s, %zu model and report files done): no RESULTS.md, the "
              "earlier one removed; killed %.2f s into the last training: no RESULTS.md, %d files under final names all the "
              "other run's, %d staged or checkpoints\n",
              last_write.seconds, reference.size(), t, whole_files, other);
}

}  // namespace
}  // namespace ratbody
