// Killed runs of the commands that write what users keep (issue 22 item 3): `simulate`, `predict`, `eval` and
// `annotate` SIGKILLed at seeded times leave no file under a final name that is not the finished run's: every
// file found under the output's final names after a kill holds the bytes the uninterrupted run writes there
// (names being staged, OUT.partial, .predict.partial/, NAME.tmp, .OUT.tmp-PID, are not final and are counted).
// Each command runs once whole, into the same path, for the reference bytes, its duration and when it starts to
// write; 4 kills each, at times drawn from a seed per command (kill_and_check).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include "support/files.hpp"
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
  kill_and_check("annotate", "annotate --model " + inputs().model + " --data " + inputs().data + " --split D1-a --out " + labelled,
                 labelled, 25);
}

}  // namespace
}  // namespace ratbody
