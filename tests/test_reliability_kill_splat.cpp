// Killed runs of `ratbody splat train` (issue 22 item 3): its checkpoint is OUT.checkpoint (written every
// --checkpoint-every iterations through write_file_atomically, removed when the run ends) and OUT is written once, at
// the end, so a killed run leaves no OUT; --resume continues from the checkpoint bit for bit. The tool is SIGKILLed
// inside the write of the checkpoint (a seeded number of its bytes let through) and a seeded delay after its first
// checkpoint's temporary appears, each run resumed by the next, until one ends by itself: OUT then holds the bytes of
// an uninterrupted run and the checkpoint is gone. After every kill, OUT is absent and the checkpoint is absent or
// whole (it reads back, at an iteration that is a multiple of --checkpoint-every), and a kill inside a write leaves it
// as it was before. A dead run's temporary OUT.tmp-PID.safetensors is removed by the next. Tiny: 1 frame, 2 cameras
// at half resolution, 30 iterations on the ref backend (about 4-8 s uninterrupted under the validation layer, most of
// it the start: the model, the surfaces, the images).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "ratbody/io/safetensors.hpp"
#include "support/files.hpp"
#include "support/killed_run.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using test::KillPlan;

constexpr int kIterations = 30, kCheckpointEvery = 10;

struct Setup {
  std::string data, model;
};

const Setup& setup() {
  static const Setup s = [] {
    Setup x;
    x.data = test::temp_path("kill_splat_data");
    x.model = test::temp_path("kill_splat_model.safetensors");
    const auto sim = test::run_and_kill("simulate --out " + x.data + " --frames 24 --images", {});
    EXPECT_EQ(sim.code, 0) << sim.out;
    const auto t = test::run_and_kill("train --data " + x.data + " --split D1-a --out " + x.model +
                                          " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0",
                                      {});
    EXPECT_EQ(t.code, 0) << t.out;
    return x;
  }();
  return s;
}

std::string splat_args(const std::string& out) {
  return "splat train --backend ref --data " + setup().data + " --model " + setup().model +
         " --session s07w --frames 0:0 --train-cameras 0,2 --scale 0.5 --iterations " + std::to_string(kIterations) +
         " --checkpoint-every " + std::to_string(kCheckpointEvery) + " --densify-every 10 --resume --out " + out;
}

// The iteration of the checkpoint at `out`; -1 when there is none. Fails the test when it does not read back.
int checkpoint_iteration(const std::string& out) {
  if (!fs::exists(out)) return -1;
  try {
    return std::stoi(io::read_safetensors(out).metadata.at("iteration"));
  } catch (const std::exception& e) {
    ADD_FAILURE() << out << " does not read back as a checkpoint: " << e.what();
    return -2;
  }
}

TEST(ReliabilityKillSplat, killed_and_resumed_it_ends_with_the_uninterrupted_bytes) {
  const std::string whole_out = test::temp_path("kill_splat_whole.safetensors");
  const auto whole = test::run_and_kill(splat_args(whole_out), {});
  ASSERT_EQ(whole.code, 0) << whole.out;
  const std::string reference = test::read_file(whole_out);
  ASSERT_GT(reference.size(), 100000u);

  const std::string place = test::temp_path("kill_splat");  // a folder of OUT's own, watched for its first file
  fs::create_directories(place);
  const std::string out = place + "/g.safetensors", checkpoint = out + ".checkpoint";
  std::mt19937_64 rng(2212);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  int kills = 0;
  std::string log;
  // 1: inside the first write of the checkpoint (none yet); 2: a seeded 0-0.2 s after the first checkpoint's temporary
  // appears (in its write, or just after: each run is placed by its own events, not by the machine's speed); 3: inside
  // the first checkpoint write the resumed run makes (the checkpoint must stay as it was).
  for (int k = 0; k < 3; ++k) {
    const int before = checkpoint_iteration(checkpoint);
    const bool in_write = k != 1;
    const size_t bytes = size_t(uniform(0, double(reference.size())));
    const double t = uniform(0, 0.2);
    const auto r = test::run_and_kill(splat_args(out), in_write ? KillPlan::inside(checkpoint, bytes) : KillPlan::after_first_entry(t), place);
    if (!r.killed) {
      ASSERT_EQ(r.code, 0) << r.out;
      break;  // it ended first
    }
    ++kills;
    const int after = checkpoint_iteration(checkpoint);
    EXPECT_FALSE(fs::exists(out)) << "a killed run left OUT, which looks like a finished run's";
    char b[160];
    if (in_write)
      std::snprintf(b, sizeof b, "%sinside the checkpoint's write after %zu bytes (checkpoint %d before, %d after)", log.empty() ? "" : "; ", bytes,
                    before, after);
    else
      std::snprintf(b, sizeof b, "%s%.2f s after the first checkpoint's temporary appeared (checkpoint %d before, %d after)",
                    log.empty() ? "" : "; ", t, before, after);
    log += b;
    if (in_write) {
      EXPECT_TRUE(r.write_held) << r.out;
      EXPECT_EQ(after, before) << "a kill inside the write of the checkpoint changed it";
    }
    EXPECT_GE(after, before) << "the checkpoint went back";
    EXPECT_LT(after, kIterations) << "killed before the end, yet the checkpoint holds the last iteration";
    if (after >= 0) EXPECT_EQ(after % kCheckpointEvery, 0) << "a checkpoint between --checkpoint-every iterations";
  }
  EXPECT_EQ(kills, 3) << log;

  // A kill inside a write leaves the partial temporary under the dead run's pid (the FIFOs above are the test's own,
  // removed): the next run removes it; a live process's stays.
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string stale = out + ".tmp-" + std::to_string(dead) + ".safetensors";
  const std::string live = out + ".tmp-" + std::to_string(getpid()) + ".safetensors";
  std::ofstream(stale) << "partial";
  std::ofstream(live) << "being written";
  const auto end = test::run_and_kill(splat_args(out), {});
  ASSERT_EQ(end.code, 0) << end.out;
  EXPECT_FALSE(fs::exists(stale)) << "a dead run's temporary is left";
  EXPECT_TRUE(fs::exists(live)) << "a live process's temporary was removed";
  EXPECT_FALSE(fs::exists(checkpoint)) << "the checkpoint is left after the run ended";
  fs::remove(live);
  EXPECT_TRUE(test::read_file(out) == reference) << "resumed after " << kills << " kills, OUT differs from the uninterrupted run's";
  std::printf("splat train (%.1f s whole, %zu bytes) killed %d times: %s; resumed to the end: %s\n", whole.seconds, reference.size(),
              kills, log.c_str(), test::read_file(out) == reference ? "byte-equal" : "DIFFERENT");
}

}  // namespace
}  // namespace ratbody
