// The tool end to end, as a lab runs it: simulate, train, eval (report + histogram), and predict on every
// real keypoint fixture in ../shared/fixtures with the map the project ships for its skeleton; the outputs
// are read back. Bad input: exit code 2, a message naming the file, and nothing written.
#include <gtest/gtest.h>

#include "support/run_cli.hpp"
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/surface.hpp"
#include "support/files.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;

using Result = ratbody::test::CliResult;
using ratbody::test::run_cli;
Result run(const std::string& args) { return run_cli(args); }

std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ls(line);
  for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
  return f;
}
std::string joined(const std::vector<std::string>& f) {
  std::string line;
  for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
  return line + "\n";
}

// A copy of a dataset: its folders linked, its other files copied, every line of its CSV files replaced by what
// `rewrite(file name, line)` returns (the line itself with its newline to keep it, "" to drop it).
void copy_dataset(const fs::path& data, const fs::path& copy,
                  const std::function<std::string(const std::string&, const std::string&)>& rewrite) {
  fs::create_directories(copy);
  for (const auto& e : fs::directory_iterator(data)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory()) {
      fs::create_directory_symlink(e.path(), copy / name);
    } else if (e.path().extension() != ".csv") {
      fs::copy_file(e.path(), copy / name);
    } else {
      std::istringstream in(test::read_file(e.path()));
      std::ofstream out(copy / name);
      for (std::string line; std::getline(in, line);) out << rewrite(name, line);
    }
  }
}

// One tiny model for the whole binary: trained for 3 epochs on a short simulated dataset.
const std::string& model_path() {
  static const std::string path = [] {
    const std::string data = test::temp_path("pipeline_data"), model = test::temp_path("pipeline.safetensors");
    Result s = run("simulate --out " + data + " --frames 120");
    EXPECT_EQ(s.code, 0) << s.out;
    Result t = run("train --data " + data + " --split D1-a --out " + model +
                   " --epochs 3 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 2 --initial-guess arap");
    // ARAP's initial guess, not the default ridge: this rat model also predicts the mouse fixtures below, and a
    // ridge fitted on rats extrapolates a mouse's points off any surface (11-13 mm from the fitted dense mesh).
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

// With `meshes`, predict also writes a whole surface per frame: one PLY per predicted frame, every one on the same
// connectivity, and (every 10th read back) passing within 1 mm of that frame's predicted points, which it is fitted to.
void expect_meshes_fit_the_points(const std::string& out, const io::SurfaceTrack& h5) {
  size_t meshes = 0, checked = 0;
  for (const auto& e : fs::directory_iterator(out + "/meshes")) meshes += e.path().extension() == ".ply";
  geom::Mesh first;
  for (size_t f = 0; f < h5.num_frames(); ++f) {
    const std::string path = io::surface_ply_path(out + "/meshes", "mesh", h5.frames[f]);
    ASSERT_EQ(fs::exists(path), h5.is_valid(f, 0)) << path;
    if (!h5.is_valid(f, 0) || (checked++ % 10) != 0) continue;
    const geom::Mesh mesh = geom::read_ply(path);
    if (first.V.size() == 0) first = mesh;
    ASSERT_EQ(mesh.V.rows(), first.V.rows()) << path;
    ASSERT_TRUE(mesh.F == first.F) << path;
    ASSERT_TRUE(mesh.V.allFinite()) << path;
    const geom::ClosestPointTree tree(mesh);
    double worst = 0;
    for (size_t j = 0; j < h5.num_points(); ++j) {
      const float* p = &h5.xyz[(f * h5.num_points() + j) * 3];
      worst = std::max(worst, tree.query(Eigen::Vector3d(p[0], p[1], p[2])).distance);
    }
    EXPECT_LT(worst, 1.0) << path << ": a predicted point " << worst << " mm from the mesh";
  }
  EXPECT_EQ(meshes, checked);
  EXPECT_GT(first.F.rows(), 1000) << "a whole surface, not the points alone";
}

void expect_predicts(const std::string& keypoints, const std::string& extra, const std::string& name, size_t frames,
                     bool meshes = false) {
  const std::string out = test::temp_path("pred_" + name);
  const Result r = run("predict --model " + model_path() + " --keypoints " + keypoints + " " + extra + " --out " + out +
                       (meshes ? " --meshes" : ""));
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
  if (meshes) expect_meshes_fit_the_points(out, h5);
  // Every predicted frame's pose novelty against the model's training poses (a rat's), flagged beyond its limit:
  // a mouse is far from every pose of the simulated rat the model was trained on.
  std::istringstream nov(test::read_file(out + "/novelty.csv"));
  std::string line;
  std::getline(nov, line);
  EXPECT_EQ(line, "frame,novelty_mm,novel");
  size_t rows = 0, novel = 0;
  for (; std::getline(nov, line); ++rows) {
    const auto f = fields_of(line);
    ASSERT_GE(f.size(), 1u) << line;
    if (f.size() == 3) novel += f[2] == "1";
  }
  EXPECT_EQ(rows, valid_frames);
  EXPECT_GT(novel, valid_frames / 2) << "a mouse's poses are not a simulated rat's";
  EXPECT_NE(r.out.find(std::to_string(novel) + " of " + std::to_string(valid_frames) + " frames are novel"), std::string::npos) << r.out;
  EXPECT_NE(test::read_file(out + "/surface.json").find("\"novel_frames\": " + std::to_string(novel)), std::string::npos);
}

TEST(CliPipeline, predict_reads_the_dannce_fixture_with_its_map_and_writes_meshes) {
  const std::string shared = RATBODY_SHARED_DIR;
  expect_predicts(shared + "/fixtures/dannce/save_data_AVG.mat", "--map " + std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22.json",
                  "dannce", 1000, /*meshes=*/true);
}

TEST(CliPipeline, predict_reads_the_sleap_anipose_fixture_with_its_map) {
  const std::string shared = RATBODY_SHARED_DIR;
  expect_predicts(shared + "/fixtures/sleap_anipose/mouse_points3d.h5",
                  "--up -y --map " + std::string(RATBODY_SOURCE_DIR) + "/assets/maps/sleap_mouse34.json", "sleap", 3600);
}

// DANNCE's predictions jitter from sample to sample: smoothed in time (σ per keypoint by cross-validation) the
// predicted surfaces move less between samples, and the frames that could not be predicted stay the same ones
// (no keypoint is invented).
TEST(CliPipeline, predict_smooths_a_real_files_tracks_in_time) {
  const std::string shared = RATBODY_SHARED_DIR;
  const std::string args = " --keypoints " + shared + "/fixtures/dannce/save_data_AVG.mat --map " + std::string(RATBODY_SOURCE_DIR) +
                           "/assets/maps/dannce_mouse22.json --model " + model_path();
  const std::string raw = test::temp_path("pred_dannce_raw"), smooth = test::temp_path("pred_dannce_smooth");
  Result a = run("predict" + args + " --out " + raw);
  Result b = run("predict" + args + " --smooth-keypoints auto --out " + smooth);
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("keypoints smoothed in time"), std::string::npos) << b.out;
  EXPECT_EQ(a.out.find("keypoints smoothed in time"), std::string::npos) << a.out;
  const io::SurfaceTrack sa = io::read_surface_h5(raw + "/surface.h5"), sb = io::read_surface_h5(smooth + "/surface.h5");
  ASSERT_EQ(sa.num_frames(), sb.num_frames());
  auto step = [](const io::SurfaceTrack& s) {  // mean distance a point moves between consecutive valid samples
    double sum = 0;
    long n = 0;
    for (size_t f = 0; f + 1 < s.num_frames(); ++f)
      for (size_t j = 0; j < s.num_points(); ++j) {
        if (!s.is_valid(f, j) || !s.is_valid(f + 1, j)) continue;
        const float* p = &s.xyz[(f * s.num_points() + j) * 3];
        const float* q = &s.xyz[((f + 1) * s.num_points() + j) * 3];
        sum += std::sqrt(double((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2])));
        ++n;
      }
    return n > 0 ? sum / n : -1.0;
  };
  for (size_t f = 0; f < sa.num_frames(); ++f) EXPECT_EQ(sa.is_valid(f, 0), sb.is_valid(f, 0)) << f;
  EXPECT_GT(step(sa), 0.0);
  EXPECT_LT(step(sb), 0.8 * step(sa)) << "smoothed " << step(sb) << " mm per frame, raw " << step(sa);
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

// eval scores rats without beads on truth_markers.csv: the 7 w rat's labelled test markers moved out of
// markers.csv into truth_markers.csv (named as the model's points) give the same report as the markers did.
TEST(CliPipeline, eval_scores_truth_markers_like_the_markers_they_replace) {
  model_path();
  const fs::path data = test::temp_path("pipeline_data"), copy = test::temp_path("truth_data");
  // D1-a's test frames are part 1 of the 7 w rat's session: frames 0 .. 120 / 12 - 1 (simulate --frames 120).
  std::ostringstream truth;
  truth << "session,frame,individual,marker,x,y,z\n";
  int moved = 0;
  copy_dataset(data, copy, [&](const std::string& name, const std::string& line) {
    const auto f = fields_of(line);
    if (name == "markers.csv" && f.size() == 8 && f[0] == "s07w" && f[7] == "manual" && std::stoi(f[1]) < 10) {
      truth << joined({f[0], f[1], f[2], f[2] + "/" + f[3], f[4], f[5], f[6]});
      ++moved;
      return std::string();
    }
    return line + "\n";
  });
  ASSERT_GT(moved, 20);
  std::ofstream(copy / "truth_markers.csv") << truth.str();
  const std::string args = " --split D1-a --no-template-fit --model " + model_path();
  Result a = run("eval --data " + data.string() + " --report " + test::temp_path("truth_report_a") + args);
  Result b = run("eval --data " + copy.string() + " --report " + test::temp_path("truth_report_b") + args);
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  auto overall = [](const std::string& out) {  // the "eval: METHOD mean ... over N points" lines
    std::string lines;
    std::istringstream s(out);
    for (std::string l; std::getline(s, l);)
      if (l.rfind("eval: ", 0) == 0 && l.find(" over ") != std::string::npos) lines += l + "\n";
    return lines;
  };
  EXPECT_FALSE(overall(a.out).empty()) << a.out;
  EXPECT_EQ(overall(a.out), overall(b.out)) << b.out;
  EXPECT_NE(test::read_file(fs::path(test::temp_path("truth_report_b")) / "report.md").find("truth_markers.csv"), std::string::npos);
  // A truth row naming an individual the dataset does not have is bad input.
  std::ofstream(copy / "truth_markers.csv", std::ios::app) << "s07w,0,rat_99w,rat_7w/d00,1,2,3\n";
  Result c = run("eval --data " + copy.string() + " --report " + test::temp_path("truth_report_c") + args);
  EXPECT_EQ(c.code, 2) << c.out;
  EXPECT_NE(c.out.find("truth_markers.csv"), std::string::npos) << c.out;
}

// A rat the model has not met gets a test-time round of C, T on its masks. The round moves the model's figures,
// not the ARAP baseline's, which has no silhouettes. The new rat: the 7 w rat's frames under another name
// (keypoints, markers), scored on its test frames' markers, moved to truth_markers.csv under the 7 w rat's names.
TEST(CliPipeline, eval_of_a_new_rat_keeps_the_arap_baseline_off_the_test_time_round) {
  model_path();
  const fs::path data = test::temp_path("pipeline_data"), copy = test::temp_path("twin_data");
  std::ostringstream truth;
  truth << "session,frame,individual,marker,x,y,z\n";
  copy_dataset(data, copy, [&](const std::string& name, const std::string& line) {
    auto f = fields_of(line);
    if ((name == "keypoints.csv" || name == "markers.csv") && f.size() > 2 && f[2] == "rat_7w") {
      if (name == "markers.csv" && std::stoi(f[1]) < 10 && f.size() == 8 && f[7] == "manual") {  // D1-a's test frames
        truth << joined({f[0], f[1], "rat_twin", "rat_7w/" + f[3], f[4], f[5], f[6]});
        return std::string();
      }
      f[2] = "rat_twin";
      return joined(f);
    }
    if (name == "individuals.csv" && !f.empty() && f[0] == "rat_7w") {
      f[0] = "rat_twin";
      return line + "\n" + joined(f);  // the 7 w rat stays: the truth rows name its points
    }
    return line + "\n";
  });
  std::ofstream(copy / "truth_markers.csv") << truth.str();
  const std::string args = " --model " + model_path() + " --data " + copy.string() + " --split D1-a --no-template-fit";
  Result with = run("eval" + args + " --tto-steps 8 --report " + test::temp_path("new_rat_tto"));
  Result without = run("eval" + args + " --tto-steps 0 --report " + test::temp_path("new_rat_no_tto"));
  ASSERT_EQ(with.code, 0) << with.out;
  ASSERT_EQ(without.code, 0) << without.out;
  EXPECT_NE(with.out.find("rat_twin is new to the model"), std::string::npos) << with.out;
  EXPECT_NE(with.out.find("C and T from the 1 rat it met"), std::string::npos) << with.out;
  EXPECT_NE(with.out.find("test-time optimisation on"), std::string::npos) << with.out;
  auto line = [](const std::string& out, const std::string& method) {
    const size_t at = out.find("eval: " + method);
    return at == std::string::npos ? std::string("(none)") : out.substr(at, out.find('\n', at) - at);
  };
  // Without the round the twin starts from the one rat the model met, at the twin's size: that is the 7 w rat's
  // own parameters (up to the size read off the test frames alone), so it scores as the 7 w rat does. (This tiny
  // model's rounds barely move T, so C = size, T = 0 scores the same here; the start's arithmetic is tested in
  // test_model_train's new_rat_params test, and its effect on the paper preset is in docs/RESULTS.md.)
  auto mean_mm = [&](const std::string& out) {
    const std::string l = line(out, "RatBodyFormer");
    const size_t at = l.find("mean ");
    return at == std::string::npos ? -1.0 : std::stod(l.substr(at + 5));
  };
  Result own = run("eval --model " + model_path() + " --data " + data.string() + " --split D1-a --no-template-fit --report " +
                   test::temp_path("new_rat_own"));
  ASSERT_EQ(own.code, 0) << own.out;
  printf("the 7 w rat: %.3f mm; its twin, new to the model, without the round: %.3f mm\n", mean_mm(own.out), mean_mm(without.out));
  EXPECT_NEAR(mean_mm(without.out), mean_mm(own.out), 0.02 * mean_mm(own.out)) << without.out << own.out;
  EXPECT_NE(line(with.out, "ARAP initial guess"), "(none)") << with.out;
  EXPECT_EQ(line(with.out, "ARAP initial guess"), line(without.out, "ARAP initial guess"));
  EXPECT_NE(line(with.out, "RatBodyFormer"), line(without.out, "RatBodyFormer"));
  // The C_B, T_B-only round has no L_c, and says so rather than print a zero L_c.
  Result body_only = run("eval" + args + " --tto-steps 4 --tto-keypoint-params 0 --report " + test::temp_path("new_rat_body_only"));
  ASSERT_EQ(body_only.code, 0) << body_only.out;
  EXPECT_NE(body_only.out.find("(no L_c: the C_B, T_B-only round does not have it)"), std::string::npos) << body_only.out;
  EXPECT_EQ(line(body_only.out, "ARAP initial guess"), line(without.out, "ARAP initial guess"));
}

// `ratbody experiment` on the pipeline's data, one split and one epoch: every table it promises is written, with
// figures that are numbers; a split the dataset does not have is bad input.
TEST(CliPipeline, experiment_writes_the_d1_noise_and_ablation_tables) {
  model_path();  // the data
  const std::string data = test::temp_path("pipeline_data"), out = test::temp_path("experiment");
  Result r = run("experiment paper --data " + data + " --out " + out + " --splits D1-a --epochs 1");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string md = test::read_file(out + "/RESULTS.md");
  for (const char* s : {"| D1-a | ", "| 8 mm | ", "| without the rotation", "## D3 (unseen ages)", "Wall time"})
    EXPECT_NE(md.find(s), std::string::npos) << s << "\n" << md;
  EXPECT_EQ(md.find("nan"), std::string::npos) << md;
  EXPECT_EQ(md.find("| D1-b | "), std::string::npos) << md;  // not asked for
  for (const char* f : {"report_D1-a/report.json", "report_D1-a_noise8/histogram.png", "report_D1-a_noise8_smoothed/report.json",
                        "report_D1-a_no_rotate/report.md"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  // The noise rows' reference, the clean prediction posed by the noisy keypoints' rigid fit: at 8 mm it is worse
  // than the clean prediction (the pose costs something), and at a noise of 1e-9 mm it is the clean prediction.
  const char* kPosed = "clean-keypoint prediction, posed by the noisy keypoints";
  auto mean_of = [](const std::string& report, const std::string& method) {
    const auto j = nlohmann::json::parse(test::read_file(report + "/report.json"));
    for (const auto& m : j.at("methods"))
      if (m.at("name") == method) return m.at("overall").at("mean_mm").get<double>();
    return -1.0;
  };
  const double clean = mean_of(out + "/report_D1-a", "RatBodyFormer");
  EXPECT_EQ(mean_of(out + "/report_D1-a", kPosed), -1.0) << "no noise, no reference";
  EXPECT_GT(mean_of(out + "/report_D1-a_noise8", kPosed), clean + 1.0);
  // Smoothed in time, the 8 mm keypoints cost less (the jitter is independent from frame to frame).
  EXPECT_LT(mean_of(out + "/report_D1-a_noise8_smoothed", "RatBodyFormer"), mean_of(out + "/report_D1-a_noise8", "RatBodyFormer"));
  EXPECT_NE(md.find("| RatBodyFormer, keypoints smoothed in time |"), std::string::npos) << md;
  const std::string tiny = test::temp_path("experiment_noise_tiny");
  r = run("eval --model " + out + "/D1-a.safetensors --data " + data + " --split D1-a --backend ref --no-template-fit --keypoint-noise 1e-9 --report " + tiny);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NEAR(mean_of(tiny, kPosed), clean, 1e-4);
  EXPECT_NEAR(mean_of(tiny, "RatBodyFormer"), clean, 1e-4);
  r = run("experiment paper --data " + data + " --out " + test::temp_path("experiment_bad") + " --splits D9-z");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("D9-z"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace ratbody
