// Resources (issue 22 item 4) through the tool: a disk that fills up while a dataset is written and an output
// folder that cannot be made end `ratbody import` with exit 2, the path named, and nothing left behind (neither
// the dataset nor its OUT.partial). The full disk is a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored so that
// write() fails with EFBIG as on a full disk) set in the child before it runs the tool; the folder that cannot be
// made lies under a regular file. Both work for root (CI) as for a user, where a read-only folder would not.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include "ratbody/data/dataset.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/safetensors.hpp"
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
  // What epoch 1 saved (its step took a finite loss) has finite weights.
  if (std::filesystem::exists(model)) {
    const io::SafetensorsFile f = io::read_safetensors(model);
    for (const auto& [name, t] : f.tensors)
      for (float v : t.data) ASSERT_TRUE(std::isfinite(v)) << name;
  }
}

}  // namespace
}  // namespace ratbody
