// Resources (issue 22 item 4) through the tool: a disk that fills up while a dataset is written and an output
// folder that cannot be made end `ratbody import` with exit 2, the path named, and nothing left behind (neither
// the dataset nor its OUT.partial). The full disk is a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored so that
// write() fails with EFBIG as on a full disk) set in the child before it runs the tool; the folder that cannot be
// made lies under a regular file. Both work for root (CI) as for a user, where a read-only folder would not.
#include <gtest/gtest.h>
#include <Eigen/Core>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ratbody/data/dataset.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/io/surface.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using test::CliResult;

// The tool run through /bin/sh with every file it writes limited to `max_file_bytes` (0: no limit); stdout and
// stderr captured.
CliResult run_with_file_limit(const std::string& args, rlim_t max_file_bytes) {
  const std::string cmd = "RATBODY_VALIDATION=1 " + std::string(RATBODY_CLI_PATH) + " " + args;
  int fd[2];
  if (pipe(fd) != 0) return {-1, "pipe failed"};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fd[1], 1);
    dup2(fd[1], 2);
    close(fd[0]);
    close(fd[1]);
    if (max_file_bytes > 0) {
      std::signal(SIGXFSZ, SIG_IGN);  // inherited across exec: a write past the limit fails (EFBIG), as on a full disk
      const rlimit lim{max_file_bytes, max_file_bytes};
      if (setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(120);
    }
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(121);
  }
  close(fd[1]);
  CliResult r{-1, ""};
  char buf[4096];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) r.out.append(buf, size_t(n));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  EXPECT_EQ(r.out.find("Vulkan validation"), std::string::npos) << args << ": " << r.out;
  return r;
}

// A standing rat, the model's keypoints in mm, walking along x: 48 frames, every keypoint observed.
std::string rat_anipose_csv() {
  static const float rat[10][3] = {{100, 0, 40}, {85, 10, 50}, {85, -10, 50}, {70, 15, 55}, {70, -15, 55},
                                   {60, 20, 2},  {55, -20, 0}, {-30, 25, 1},  {-35, -25, 3}, {-70, 0, 30}};
  std::ostringstream os;
  for (const char* k : io::kModelKeypoints) os << k << "_x," << k << "_y," << k << "_z,";
  os << "fnum\n";
  for (int f = 0; f < 48; ++f) {
    for (const auto& p : rat) os << p[0] + 5 * f << "," << p[1] << "," << p[2] << ",";
    os << f << "\n";
  }
  return os.str();
}

std::string identity_map() {
  std::string m = R"({"format": "ratbody-keypoint-map", "version": 1, "keypoints": {)";
  for (size_t k = 0; k < 10; ++k) m += std::string(k ? ", " : "") + "\"" + io::kModelKeypoints[k] + "\": \"" + io::kModelKeypoints[k] + "\"";
  return m + "}}";
}

std::string import_args(const std::string& out) {
  static const std::string kp = test::write_text("rel_rat.csv", rat_anipose_csv());
  static const std::string map = test::write_text("rel_map.json", identity_map());
  return "import --keypoints " + kp + " --map " + map + " --fps 30 --age-weeks 8 --out " + out;
}

// Nothing that looks like a dataset, whole or partial, and no temporary beside where it would be.
void expect_nothing_written(const std::string& out) {
  EXPECT_FALSE(fs::exists(out)) << out;
  EXPECT_FALSE(fs::exists(out + ".partial")) << out << ".partial";
  const fs::path parent = fs::path(out).parent_path();
  std::error_code ec;
  if (fs::is_directory(parent, ec))
    for (const auto& e : fs::directory_iterator(parent))
      EXPECT_EQ(e.path().filename().string().rfind(fs::path(out).filename().string() + ".", 0), std::string::npos) << e.path();
}

TEST(ReliabilityCli, import_writes_the_dataset_when_the_disk_has_room) {
  const std::string out = test::temp_path("rel_import_ok");
  const CliResult r = run_with_file_limit(import_args(out), 1 << 20);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(data::read_dataset(out).keypoints.size(), 480u);
}

// keypoints.csv (about 12 kB) does not fit under a 4 kB limit: the write fails part-way, as on a full disk.
TEST(ReliabilityCli, a_full_disk_ends_import_with_exit_2_naming_the_file_and_leaves_nothing) {
  const std::string dir = test::temp_path("rel_full_disk");
  fs::create_directories(dir);
  const std::string out = dir + "/dataset";
  const CliResult r = run_with_file_limit(import_args(out), 4096);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(out + ".partial/keypoints.csv: write failed (disk full?)"), std::string::npos) << r.out;
  expect_nothing_written(out);
  EXPECT_TRUE(fs::is_empty(dir)) << "left behind in " << dir;
}

// An output folder under a regular file cannot be made, for root as for anyone.
TEST(ReliabilityCli, an_output_folder_that_cannot_be_made_ends_import_with_exit_2_naming_it) {
  const std::string file = test::write_text("rel_regular_file", "not a folder\n");
  const std::string out = file + "/dataset";
  const CliResult r = run_with_file_limit(import_args(out), 0);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(out + ".partial: cannot create the dataset folder: Not a directory"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
  expect_nothing_written(out);
  EXPECT_EQ(test::read_file(file), "not a folder\n");
}

// ---- predict on numbers that go bad ----------------------------------------------------------------------
// A tiny model (1 epoch on a short simulated dataset; what it predicts does not matter here, only which frames) and 24 frames of one of its
// rats' keypoints as an Anipose CSV, each cell through `cell` ("" keeps the value, "<empty>" leaves it empty).
struct PredictFixture {
  std::string model;
  io::KeypointTrack rat;  // rat_7w's keypoints, model order, mm
};

const PredictFixture& predict_fixture() {
  static const PredictFixture fx = [] {
    PredictFixture x;
    const std::string data = test::temp_path("rel_predict_data");
    x.model = test::temp_path("rel_predict.safetensors");
    EXPECT_EQ(run_with_file_limit("simulate --out " + data + " --frames 48", 0).code, 0);
    const CliResult t = run_with_file_limit("train --data " + data + " --split D1-a --out " + x.model +
                                                " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2"
                                                " --ct-every 0 --initial-guess arap",
                                            0);
    EXPECT_EQ(t.code, 0) << t.out;
    io::KeypointReadOptions o;
    o.session = "s07w", o.individual = "rat_7w";
    x.rat = io::read_keypoints(data, io::KeypointFormat::ratbody, std::nullopt, o);
    return x;
  }();
  return fx;
}

// Regular files under `dir` (recursively), by path: what a user would take for output.
std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
    if (it->is_regular_file()) out.push_back(it->path().string());
  return out;
}

// The other writers on a full disk: simulate (into OUT.partial, removed on the failure), train (OUT.best, the model
// renamed onto OUT at the end), eval (report files through NAME.tmp) and predict (OUT/.predict.partial) end with
// exit 2 naming the file, and leave no file: of eval, only the empty report folder it made.
TEST(ReliabilityCli, a_full_disk_ends_simulate_train_eval_and_predict_with_exit_2_naming_the_file_and_leaves_nothing) {
  const std::string model = predict_fixture().model, data = test::temp_path("rel_predict_data");
  const std::string dir = test::temp_path("rel_full_disk_writers");
  fs::create_directories(dir);

  const CliResult sim = run_with_file_limit("simulate --out " + dir + "/data --frames 24", 20 << 10);
  EXPECT_EQ(sim.code, 2) << sim.out;
  EXPECT_NE(sim.out.find(dir + "/data.partial/"), std::string::npos) << sim.out;
  EXPECT_NE(sim.out.find("write failed (disk full?)"), std::string::npos) << sim.out;
  EXPECT_TRUE(fs::is_empty(dir)) << "simulate left something in " << dir;

  const CliResult tr = run_with_file_limit("train --data " + data + " --split D1-a --out " + dir + "/m.safetensors --epochs 2 --d 16 "
                                           "--heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0",
                                           100 << 10);
  EXPECT_EQ(tr.code, 2) << tr.out;
  EXPECT_NE(tr.out.find(dir + "/m.safetensors.best: write failed (disk full?)"), std::string::npos) << tr.out;
  EXPECT_TRUE(fs::is_empty(dir)) << "train left something in " << dir;

  const CliResult ev = run_with_file_limit("eval --model " + model + " --data " + data + " --split D1-a --tto-steps 5 --report " + dir + "/report",
                                           30 << 10);
  EXPECT_EQ(ev.code, 2) << ev.out;
  EXPECT_NE(ev.out.find(dir + "/report"), std::string::npos) << ev.out;
  EXPECT_NE(ev.out.find("disk full?"), std::string::npos) << ev.out;
  EXPECT_EQ(files_in(dir), std::vector<std::string>{}) << "eval left files in " << dir;
  fs::remove_all(dir + "/report");

  const CliResult pr = run_with_file_limit("predict --model " + model + " --keypoints " + data + " --session s07w --individual rat_7w "
                                           "--frames 0:12 --meshes --out " + dir + "/pred",
                                           20 << 10);
  EXPECT_EQ(pr.code, 2) << pr.out;
  EXPECT_NE(pr.out.find(dir + "/pred/.predict.partial/"), std::string::npos) << pr.out;
  EXPECT_NE(pr.out.find("disk full?"), std::string::npos) << pr.out;
  EXPECT_TRUE(fs::is_empty(dir)) << "predict left something in " << dir;
  for (const auto& [r, name] :
       {std::pair{&sim, "ratbody simulate:"}, {&tr, "ratbody train:"}, {&ev, "ratbody eval:"}, {&pr, "ratbody predict:"}})
    if (const size_t at = r->out.find(name); at != std::string::npos)
      std::printf("%s\n", r->out.substr(at, r->out.find('\n', at) - at).c_str());  // what a user reads
}

std::string rat_csv(const std::string& name, double scale,
                    const std::function<std::string(size_t f, size_t k, int c, const io::KeypointTrack&)>& cell = {}) {
  const io::KeypointTrack& t = predict_fixture().rat;
  std::ostringstream os;
  os.precision(9);
  for (const char* k : io::kModelKeypoints) os << k << "_x," << k << "_y," << k << "_z,";
  os << "fnum\n";
  for (size_t f = 0; f < 24; ++f) {
    for (size_t k = 0; k < 10; ++k)
      for (int c = 0; c < 3; ++c) {
        std::string v = cell ? cell(f, k, c, t) : "";
        if (v.empty() && t.is_observed(f, k)) {
          std::ostringstream n;
          n.precision(9);
          n << scale * t.point(f, k)[c];
          v = n.str();
        }
        os << (v == "<empty>" ? "" : v) << ",";
      }
    os << t.frames[f] << "\n";
  }
  return test::write_text(name, os.str());
}

// Predicted points per frame number (surface.csv: one row per valid point).
std::map<int, std::vector<Eigen::Vector3d>> predicted(const std::string& out) {
  const io::SurfaceTrack s = io::read_surface_csv(out + "/surface.csv");
  std::map<int, std::vector<Eigen::Vector3d>> by_frame;
  for (size_t f = 0; f < s.num_frames(); ++f)
    for (size_t j = 0; j < s.num_points(); ++j)
      if (s.is_valid(f, j)) {
        const float* p = s.xyz.data() + 3 * (f * s.num_points() + j);
        by_frame[s.frames[f]].emplace_back(p[0], p[1], p[2]);
      }
  return by_frame;
}

CliResult predict(const std::string& csv, const std::string& out) {
  return run_with_file_limit("predict --model " + predict_fixture().model + " --keypoints " + csv + " --out " + out, 0);
}

// NaN, inf and 1e39 are single missing points: those frames are predicted from the other nine. A frame with every
// keypoint empty, and one with every keypoint at one place (no heading), are skipped and counted; their frames
// have no points in surface.csv. Every predicted coordinate is finite.
TEST(ReliabilityCli, predict_skips_frames_it_cannot_place_and_keeps_the_others) {
  const std::string csv = rat_csv("rel_bad_numbers.csv", 1, [](size_t f, size_t k, int c, const io::KeypointTrack& t) {
    if (f == 3 && k == 0) return std::string("nan");
    if (f == 5 && k == 3 && c == 0) return std::string("inf");
    if (f == 7) return std::string("<empty>");
    if (f == 9) return std::to_string(t.point(9, 0)[c]);  // every keypoint at the nose
    if (f == 11 && k == 9 && c == 0) return std::string("1e39");
    return std::string();
  });
  const std::string out = test::temp_path("rel_pred_bad");
  const CliResult r = predict(csv, out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("22 frames predicted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 without enough keypoints"), std::string::npos) << r.out;
  const auto P = predicted(out);
  const int f7 = predict_fixture().rat.frames[7], f9 = predict_fixture().rat.frames[9];
  EXPECT_EQ(P.size(), 22u);
  EXPECT_EQ(P.count(f7), 0u);
  EXPECT_EQ(P.count(f9), 0u);
  for (size_t f : {3, 5, 11}) EXPECT_EQ(P.count(predict_fixture().rat.frames[f]), 1u) << "frame index " << f;
  for (const auto& [frame, pts] : P)
    for (const auto& p : pts) ASSERT_TRUE(p.allFinite()) << "frame " << frame;
}

// A rat 10x larger or smaller than the one the model met: read as mm (within the units check's window), sized from
// its keypoint lengths as a new rat, and predicted at its size: every frame's points are the 1x rat's points scaled
// by 10 (0.1) about their centroid, to 1e-3 of the rat's size.
TEST(ReliabilityCli, predict_of_a_rat_ten_times_larger_or_smaller_is_the_same_surface_at_its_size) {
  const std::string out1 = test::temp_path("rel_pred_x1");
  ASSERT_EQ(predict(rat_csv("rel_x1.csv", 1), out1).code, 0);
  const auto P1 = predicted(out1);
  ASSERT_EQ(P1.size(), 24u);
  for (const double scale : {10.0, 0.1}) {
    const std::string out = test::temp_path("rel_pred_x" + std::to_string(scale));
    const CliResult r = predict(rat_csv("rel_x" + std::to_string(scale) + ".csv", scale), out);
    ASSERT_EQ(r.code, 0) << r.out;
    const auto P = predicted(out);
    ASSERT_EQ(P.size(), 24u) << scale;
    double worst = 0;
    for (const auto& [frame, a] : P1) {
      const auto& b = P.at(frame);
      ASSERT_EQ(a.size(), b.size());
      Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
      for (size_t j = 0; j < a.size(); ++j) ca += a[j] / double(a.size()), cb += b[j] / double(b.size());
      for (size_t j = 0; j < a.size(); ++j) worst = std::max(worst, ((b[j] - cb) / scale - (a[j] - ca)).norm());
    }
    EXPECT_LT(worst, 1e-3 * 170) << "x" << scale << ": a point off its scaled place by " << worst << " mm (at 1x)";
  }
}

// Training that meets a NaN loss (here: a learning rate of 1e30, whose first step sends the weights past float's
// range) stops with exit 2, naming the epoch, the batch and its frames, before the step that would take the NaN;
// no model it writes holds a NaN weight (train.cpp checks the loss of every batch and the weights before saving).
TEST(ReliabilityCli, training_that_meets_a_nan_loss_stops_naming_the_batch) {
  const std::string data = test::temp_path("rel_nan_data"), model = test::temp_path("rel_nan.safetensors");
  ASSERT_EQ(run_with_file_limit("simulate --out " + data + " --frames 24", 0).code, 0);
  const CliResult r = run_with_file_limit("train --data " + data + " --split D1-a --out " + model +
                                              " --epochs 3 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2"
                                              " --ct-every 0 --initial-guess arap --lr 1e30",
                                          0);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("ratbody train: train: the loss of epoch 2, batch 1 of 1 is not finite (L_3D -nan, L_p -nan; its frames s07w/rat_7w/"),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stopped before the weights took it, nothing of this epoch saved"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("epoch 2/3"), std::string::npos) << r.out;
  // What epoch 1 saved (its step took a finite loss) has finite weights; a run that stopped leaves its best epoch
  // under MODEL.best, nothing under the model's name.
  EXPECT_FALSE(std::filesystem::exists(model));
  ASSERT_TRUE(std::filesystem::exists(model + ".best"));
  for (const std::string& path : {model + ".best", model + ".train"}) {
    const io::SafetensorsFile f = io::read_safetensors(path);
    for (const auto& [name, t] : f.tensors)
      for (float v : t.data) ASSERT_TRUE(std::isfinite(v)) << path << ": " << name;
  }
}

}  // namespace
}  // namespace ratbody
