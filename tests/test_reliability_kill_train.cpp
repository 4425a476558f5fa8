// Killed runs of `ratbody train` (issue 22 item 3): the tool SIGKILLed at seeded points and resumed (`--resume`
// when a training checkpoint exists, else started again, as a user would) until it ends; the model and the
// training checkpoint then hold the bytes of an uninterrupted run. After every kill nothing stands under the final
// model's name (the best epoch so far is OUT.best until the run ends), and what stands under OUT.train and
// OUT.best reads back whole; a dead run's temporaries are removed by the next. The dataset is the small preset cut
// to 48 frames a session, the network 16 wide: 5 epochs with a C, T round before the 4th, about 8 s uninterrupted
// under the validation layer.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "ratbody/io/safetensors.hpp"
#include "support/files.hpp"
#include "support/killed_run.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using test::KillPlan;

constexpr int kEpochs = 5;  // the C, T round runs before epoch 4 (--ct-every 3)

std::string train_args(const std::string& data, const std::string& out) {
  return "train --data " + data + " --split D1-a --out " + out + " --epochs " + std::to_string(kEpochs) +
         " --ct-every 3 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --initial-guess arap --lr 0.003";
}

struct Reference {
  std::string data, model, state;  // the dataset; the uninterrupted run's model and checkpoint bytes
  double seconds = 0;
  size_t model_size = 0, state_size = 0;
};

const Reference& reference() {
  static const Reference ref = [] {
    Reference x;
    x.data = test::temp_path("kill_train_data");
    const auto sim = test::run_and_kill("simulate --out " + x.data + " --frames 48", {});
    EXPECT_EQ(sim.code, 0) << sim.out;
    const std::string out = test::temp_path("kill_train_whole.safetensors");
    const auto t = test::run_and_kill(train_args(x.data, out), {});
    EXPECT_EQ(t.code, 0) << t.out;
    x.seconds = t.seconds;
    x.model = test::read_file(out), x.state = test::read_file(out + ".train");
    x.model_size = x.model.size(), x.state_size = x.state.size();
    EXPECT_GT(x.model_size, 100000u);
    EXPECT_GT(x.state_size, x.model_size);
    EXPECT_FALSE(fs::exists(out + ".best")) << "the best epoch's model is renamed onto OUT at the end";
    return x;
  }();
  return ref;
}

// The epoch a training checkpoint has finished (-1: none; it must read back whole when it is there).
int checkpoint_epoch(const std::string& out) {
  if (!fs::exists(out + ".train")) return -1;
  const io::SafetensorsFile f = io::read_safetensors(out + ".train");
  return nlohmann::json::parse(f.metadata.at("training")).at("epoch").get<int>();
}

// After a kill: no model under the final name; the checkpoint and the staged best model read back whole.
void expect_nothing_that_looks_finished(const std::string& out, const std::string& what) {
  EXPECT_FALSE(fs::exists(out)) << what << ": a killed run left " << out;
  EXPECT_LT(checkpoint_epoch(out), kEpochs) << what;
  if (fs::exists(out + ".best")) EXPECT_NO_THROW(io::read_safetensors(out + ".best")) << what;
}

test::KilledRun train(const std::string& out, const KillPlan& plan) {
  const bool resume = fs::exists(out + ".train");
  return test::run_and_kill(train_args(reference().data, out) + (resume ? " --resume" : ""), plan);
}

// The run goes on (resumed) until it ends by itself: then it must have ended well, with the reference's bytes.
void finish_and_compare(const std::string& out, int kills) {
  const auto last = train(out, {});
  ASSERT_EQ(last.code, 0) << last.out;
  EXPECT_TRUE(test::read_file(out) == reference().model) << out << " differs from the uninterrupted run's model after " << kills
                                                         << " kills";
  EXPECT_TRUE(test::read_file(out + ".train") == reference().state)
      << out << ".train differs from the uninterrupted run's checkpoint after " << kills << " kills";
  EXPECT_FALSE(fs::exists(out + ".best"));
}

void killed_at_seeded_times_and_resumed_it_ends_with_the_uninterrupted_bytes();

// One kill in each part of a run, in this order, each resumed by the next: inside the write of epoch 1's best model
// (no checkpoint yet: started again); during epoch 2; during the C, T round; inside the write of the checkpoint
// after the round. The byte counts and delays are drawn from seed 22.
TEST(ReliabilityKillTrain, killed_in_each_part_of_a_run_or_at_seeded_times_and_resumed_it_ends_with_the_uninterrupted_bytes) {
  const Reference& ref = reference();
  std::mt19937_64 rng(22);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  const std::string out = test::temp_path("kill_train_parts.safetensors");
  int kills = 0;
  auto note = [&](const std::string& what, const test::KilledRun& k) {
    std::printf("kill %d, %s, %.2f s into the run: checkpoint at epoch %d, %s\n", kills, what.c_str(), k.seconds,
                checkpoint_epoch(out), fs::exists(out + ".best") ? "OUT.best" : "no OUT.best");
  };

  // 1. Inside the first write of the best epoch's model: OUT.best's temporary held after a seeded number of bytes.
  const size_t b1 = size_t(uniform(0, double(ref.model_size - 16384)));
  auto r = train(out, KillPlan::inside(out + ".best", b1));
  ASSERT_TRUE(r.killed && r.write_held) << r.out;
  ++kills;
  EXPECT_EQ(r.out.find("epoch 1/"), std::string::npos) << "killed inside epoch 1's write";
  note("inside OUT.best's write after " + std::to_string(b1) + " bytes", r);
  expect_nothing_that_looks_finished(out, "kill 1 (best model's write)");
  EXPECT_FALSE(fs::exists(out + ".best")) << "the first write of OUT.best never completed";
  EXPECT_EQ(checkpoint_epoch(out), -1);

  // 2. During epoch 2: a seeded delay of at most 20 ms after epoch 1's line (an epoch takes 0.1-0.3 s here).
  r = train(out, KillPlan::after("epoch 1/", uniform(0, 0.02)));
  ASSERT_TRUE(r.killed) << r.out;
  ++kills;
  note("0-20 ms after epoch 1's line", r);
  expect_nothing_that_looks_finished(out, "kill 2 (epoch 2)");
  const int e2 = checkpoint_epoch(out);
  EXPECT_GE(e2, 1);

  // 3. During the C, T round before epoch 4 (it takes seconds; the kill comes 0.1-0.5 s into it). Epoch 3's line is
  // the one flushed before the round; kill 2 leaves the checkpoint at epoch 1 (2 on a machine far faster than this).
  ASSERT_LT(e2, 3) << "kill 2 came after epoch 3: no flushed line is left before the round";
  r = train(out, KillPlan::after("epoch 3/", uniform(0.1, 0.5)));
  ASSERT_TRUE(r.killed) << r.out;
  ++kills;
  note("in the C, T round", r);
  expect_nothing_that_looks_finished(out, "kill 3 (C, T round)");
  EXPECT_EQ(r.out.find("epoch 4/"), std::string::npos) << "killed before epoch 4 ended: in the round or just after";
  EXPECT_EQ(checkpoint_epoch(out), 3);

  // 4. Inside the checkpoint's write after the round and epoch 4: OUT.train's temporary held.
  const size_t b4 = size_t(uniform(0, double(ref.state_size - 16384)));
  r = train(out, KillPlan::inside(out + ".train", b4));
  ASSERT_TRUE(r.killed && r.write_held) << r.out;
  ++kills;
  note("inside OUT.train's write after " + std::to_string(b4) + " bytes", r);
  expect_nothing_that_looks_finished(out, "kill 4 (checkpoint's write)");
  EXPECT_EQ(checkpoint_epoch(out), 3) << "the checkpoint of epoch 3 stays until epoch 4's is whole";

  std::printf("ratbody train killed %d times (checkpoint at epoch %d after the last), then resumed to the end\n", kills,
              checkpoint_epoch(out));
  // What a kill inside a write leaves (the FIFOs above are the test's own, removed): a partial temporary named with
  // the dead run's pid, which the next run removes; one of a live process (this test's) stays.
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string stale = out + ".train.tmp-" + std::to_string(dead) + ".train";
  const std::string live = out + ".best.tmp-" + std::to_string(getpid()) + ".best";
  test::write_text(fs::path(stale).filename().string(), "partial");
  test::write_text(fs::path(live).filename().string(), "being written");
  finish_and_compare(out, kills);
  EXPECT_FALSE(fs::exists(stale)) << "a dead run's temporary is left";
  EXPECT_TRUE(fs::exists(live)) << "a live process's temporary was removed";
  fs::remove(live);
  killed_at_seeded_times_and_resumed_it_ends_with_the_uninterrupted_bytes();
}

// Kills at seeded times from the start of each run (startup, epochs, writes, the round alike), at most 3; each
// resumed by the next run until one ends by itself. (In the test above, not a test of its own: ctest runs each
// test in its own process, which would make the dataset and the uninterrupted run again.)
void killed_at_seeded_times_and_resumed_it_ends_with_the_uninterrupted_bytes() {
  const Reference& ref = reference();
  std::mt19937_64 rng(2022);
  const std::string out = test::temp_path("kill_train_times.safetensors");
  int kills = 0;
  std::string when;
  for (int k = 0; k < 3; ++k) {
    const double t = std::uniform_real_distribution<double>(0.1, 0.9)(rng) * ref.seconds;
    const auto r = train(out, KillPlan::at(t));
    if (!r.killed) {
      ASSERT_EQ(r.code, 0) << r.out;
      break;
    }
    ++kills;
    char b[64];
    std::snprintf(b, sizeof b, "%s%.2f s (checkpoint %d)", when.empty() ? "" : ", ", t, checkpoint_epoch(out));
    when += b;
    expect_nothing_that_looks_finished(out, "kill at " + std::to_string(t) + " s");
  }
  std::printf("ratbody train killed %d times at %s\n", kills, when.c_str());
  EXPECT_GE(kills, 1);
  finish_and_compare(out, kills);
}

}  // namespace
}  // namespace ratbody
