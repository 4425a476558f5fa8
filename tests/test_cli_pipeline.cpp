// The tool end to end, as a lab runs it: simulate, train, eval (report + histogram), and predict on every
// real keypoint fixture in ../shared/fixtures with the map the project ships for its skeleton; the outputs
// are read back. Bad input: exit code 2, a message naming the file, and nothing written.
#include <gtest/gtest.h>

#include "support/run_cli.hpp"
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "ratbody/io/surface.hpp"
#include "support/files.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;

using Result = ratbody::test::CliResult;
using ratbody::test::run_cli;
Result run(const std::string& args) { return run_cli(args); }

// One tiny model for the whole binary: trained for 3 epochs on a short simulated dataset.
const std::string& model_path() {
  static const std::string path = [] {
    const std::string data = test::temp_path("pipeline_data"), model = test::temp_path("pipeline.safetensors");
    Result s = run("simulate --out " + data + " --frames 120");
    EXPECT_EQ(s.code, 0) << s.out;
    Result t = run("train --data " + data + " --split D1-a --out " + model +
                   " --epochs 3 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 2");
    EXPECT_EQ(t.code, 0) << t.out;
    EXPECT_NE(t.out.find("epoch 3/3"), std::string::npos) << t.out;
    Result e = run("eval --model " + model + " --data " + data + " --split D1-a --report " + test::temp_path("pipeline_report"));
    EXPECT_EQ(e.code, 0) << e.out;
    EXPECT_NE(e.out.find("ARAP initial guess"), std::string::npos) << e.out;
    return model;
  }();
  return path;
}

TEST(CliPipeline, train_and_eval_write_a_model_and_a_report_with_a_histogram) {
  ASSERT_TRUE(fs::exists(model_path()));
  ASSERT_TRUE(fs::exists(model_path() + ".train"));
  for (const char* f : {"report.json", "report.md", "histogram.png"})
    EXPECT_GT(fs::file_size(fs::path(test::temp_path("pipeline_report")) / f), 100u) << f;
}

void expect_predicts(const std::string& keypoints, const std::string& extra, const std::string& name, size_t frames) {
  const std::string out = test::temp_path("pred_" + name);
  const Result r = run("predict --model " + model_path() + " --keypoints " + keypoints + " " + extra + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  const io::SurfaceTrack csv = io::read_surface_csv(out + "/surface.csv");
  const io::SurfaceTrack h5 = io::read_surface_h5(out + "/surface.h5");
  EXPECT_EQ(h5.num_frames(), frames);
  EXPECT_EQ(csv.point_names, h5.point_names);
  EXPECT_GT(h5.num_points(), 10u);
  size_t plys = 0;
  for (const auto& e : fs::directory_iterator(out + "/points")) plys += e.path().extension() == ".ply";
  size_t valid_frames = 0;
  for (size_t f = 0; f < h5.num_frames(); ++f) valid_frames += h5.is_valid(f, 0);
  EXPECT_EQ(plys, valid_frames);
  EXPECT_GT(valid_frames, frames / 2) << r.out;
  // CSV and HDF5 hold the same numbers.
  ASSERT_EQ(csv.num_frames(), valid_frames);
  for (size_t j = 0; j < 3 * h5.num_points(); ++j) EXPECT_EQ(csv.xyz[j], h5.xyz[j]) << j;
}

TEST(CliPipeline, predict_reads_the_dannce_fixture_with_its_map) {
  const std::string shared = RATBODY_SHARED_DIR;
  expect_predicts(shared + "/fixtures/dannce/save_data_AVG.mat", "--map " + std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22.json",
                  "dannce", 1000);
}

TEST(CliPipeline, predict_reads_the_sleap_anipose_fixture_with_its_map) {
  const std::string shared = RATBODY_SHARED_DIR;
  expect_predicts(shared + "/fixtures/sleap_anipose/mouse_points3d.h5",
                  "--up -y --map " + std::string(RATBODY_SOURCE_DIR) + "/assets/maps/sleap_mouse34.json", "sleap", 3600);
}

TEST(CliPipeline, bad_keypoint_files_exit_2_naming_the_file_and_write_nothing) {
  const std::string garbled = test::write_text("garbled.csv", "fnum,nose_x,nose_y\n0,1.0,abc\n");
  const std::string out = test::temp_path("pred_bad");
  Result r = run("predict --model " + model_path() + " --keypoints " + garbled + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("garbled.csv"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = run("predict --model " + test::write_text("not_a_model.safetensors", "xx") + " --keypoints " + garbled + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = run("eval --model " + model_path() + " --data " + test::temp_path("pipeline_data") + " --split nope --report " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("nope"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace ratbody
