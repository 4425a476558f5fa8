// `ratbody predict` as a lab meets it (issue 19, items 5 and 6): --version; outputs that say what they are
// (surface.json, HDF5 attributes); a folder holding outputs refused without --overwrite, and replaced whole with
// it; --out that cannot be made refused before any work; --frames A:B; many sessions with --sessions and
// --shard I/N, each written under its own name, complete sessions skipped, and a job killed with SIGKILL that,
// restarted, ends with the same bytes as one never interrupted. The progress line and the option parsers on
// their own.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "cli/args.hpp"
#include "cli/predict_inputs.hpp"
#include "cli/progress.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/surface.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;

const std::string kDannce = std::string(RATBODY_SHARED_DIR) + "/fixtures/dannce/save_data_AVG.mat";
const std::string kSleap = std::string(RATBODY_SHARED_DIR) + "/fixtures/sleap_anipose/mouse_points3d.h5";
const std::string kMap = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22.json";

// ---- the progress line ---------------------------------------------------------------------------------

struct FakeRun {
  double now = 0;
  std::string text;
  cli::Progress progress(bool terminal, size_t total) {
    return cli::Progress("predict s1", total, terminal, [this](const std::string& s) { text += s; }, [this] { return now; }, 30);
  }
};

TEST(CliPredictProgress, line_says_frames_rate_and_time_left) {
  EXPECT_EQ(cli::Progress::line("predict s1", 0, 54000, 0), "predict s1: 0/54000 frames (0 %)");
  EXPECT_EQ(cli::Progress::line("predict s1", 1200, 54000, 10), "predict s1: 1200/54000 frames (2 %), 120.0 frames/s, 7 min 20 s left");
  EXPECT_EQ(cli::Progress::line("p", 54000, 54000, 3700), "p: 54000/54000 frames (100 %), 14.6 frames/s, 1 h 01 min in all");
  EXPECT_EQ(cli::Progress::duration(59.4), "59 s");
}

TEST(CliPredictProgress, a_log_gets_a_line_at_most_every_interval_and_a_short_run_none) {
  FakeRun r;
  {
    auto p = r.progress(false, 100);
    for (int i = 0; i < 100; ++i) r.now += 1, p.advance(1);  // 100 s in all
    p.finish();
  }
  // Lines at 30, 60, 90 s and the last; whole lines, no carriage returns.
  EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 4) << r.text;
  EXPECT_EQ(r.text.find('\r'), std::string::npos);
  EXPECT_NE(r.text.find("predict s1: 30/100 frames (30 %), 1.0 frames/s, 1 min 10 s left\n"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("100/100 frames (100 %), 1.0 frames/s, 1 min 40 s in all\n"), std::string::npos) << r.text;
  FakeRun quick;
  {
    auto p = quick.progress(false, 100);
    for (int i = 0; i < 100; ++i) quick.now += 0.1, p.advance(1);
    p.finish();
  }
  EXPECT_EQ(quick.text, "");
}

TEST(CliPredictProgress, a_terminal_redraws_in_place_a_few_times_a_second) {
  FakeRun r;
  {
    auto p = r.progress(true, 1000);
    for (int i = 0; i < 1000; ++i) r.now += 0.01, p.advance(1);  // 10 s
    p.finish();
  }
  const long redraws = std::count(r.text.begin(), r.text.end(), '\r');
  EXPECT_GE(redraws, 40);
  EXPECT_LE(redraws, 52);
  EXPECT_EQ(r.text.back(), '\n');
  EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1);
}

// ---- the option parsers --------------------------------------------------------------------------------

std::string bad_input(const std::function<void()>& f) {
  try {
    f();
  } catch (const cli::BadInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "no BadInput";
  return "";
}

TEST(CliPredictInputs, shard_and_frames_are_checked) {
  EXPECT_EQ(cli::parse_shard("2/5").index, 2);
  EXPECT_EQ(cli::parse_shard("2/5").count, 5);
  EXPECT_TRUE(cli::parse_shard("2/5").takes(7));
  EXPECT_FALSE(cli::parse_shard("2/5").takes(8));
  EXPECT_NE(bad_input([] { cli::parse_shard("5/5"); }).find("--shard 5/5: I must be in 0..4"), std::string::npos);
  EXPECT_NE(bad_input([] { cli::parse_shard("-1/5"); }).find("I must be in 0..4"), std::string::npos);
  EXPECT_NE(bad_input([] { cli::parse_shard("0/0"); }).find("N must be at least 1"), std::string::npos);
  EXPECT_NE(bad_input([] { cli::parse_shard("1of4"); }).find("expected I/N"), std::string::npos);
  const auto r = cli::parse_frame_range("100:300");
  EXPECT_TRUE(r.contains(100) && r.contains(299) && !r.contains(300) && !r.contains(99));
  EXPECT_TRUE(cli::parse_frame_range(":5").contains(0));
  EXPECT_FALSE(cli::parse_frame_range("7:").contains(6));
  for (const char* bad : {"5", "5:2", "3:3", "a:b", ":", "-1:4", "1:2:3"})
    EXPECT_NE(bad_input([&] { cli::parse_frame_range(bad); }).find("--frames"), std::string::npos) << bad;
}

TEST(CliPredictInputs, sessions_are_named_by_file_and_by_path_where_files_share_a_name) {
  const fs::path root = test::temp_path("names");
  for (const char* d : {"rat1/day1", "rat1/day2", "rat2"}) fs::create_directories(root / d);
  for (const char* f : {"rat1/day1/save_data_AVG.mat", "rat1/day2/save_data_AVG.mat", "rat2/other.csv"})
    std::ofstream(root / f) << "x";
  std::ofstream(root / "list.txt") << "# three sessions\nrat1/day1/save_data_AVG.mat\n\n  rat1/day2/save_data_AVG.mat\n" << (root / "rat2/other.csv").string() << "\n";
  const auto s = cli::session_inputs("", (root / "list.txt").string());
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].name, "day1_save_data_AVG");
  EXPECT_EQ(s[1].name, "day2_save_data_AVG");
  EXPECT_EQ(s[2].name, "other");
  const auto k = cli::session_inputs((root / "rat2/other.csv").string() + "," + (root / "rat1/day1/save_data_AVG.mat").string(), "");
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[1].name, "save_data_AVG");
  std::ofstream(root / "missing.txt") << "rat1/day1/save_data_AVG.mat\nrat3/none.mat\n";
  EXPECT_NE(bad_input([&] { cli::session_inputs("", (root / "missing.txt").string()); }).find("missing.txt:2: " + (root / "rat3/none.mat").string() + ": no such file"),
            std::string::npos);
  EXPECT_NE(bad_input([&] { cli::session_inputs((root / "rat2/other.csv").string() + "," + (root / "rat2/other.csv").string(), ""); }).find("listed twice"),
            std::string::npos);
  EXPECT_NE(bad_input([] { cli::session_inputs("", ""); }).find("--keypoints or --sessions is required"), std::string::npos);
  // A list line NAME<tab>PATH names its session (the workflow names each by its folder).
  std::ofstream(root / "named.txt") << "first day\trat1/day1/save_data_AVG.mat\nrat1/day2/save_data_AVG.mat\n";
  const auto n = cli::session_inputs("", (root / "named.txt").string());
  ASSERT_EQ(n.size(), 2u);
  EXPECT_EQ(n[0].name, "first day");
  EXPECT_EQ(n[1].name, "save_data_AVG");
  std::ofstream(root / "slash.txt") << "rat1/day1\trat1/day1/save_data_AVG.mat\n";
  EXPECT_NE(bad_input([&] { cli::session_inputs("", (root / "slash.txt").string()); }).find("slash.txt:1: the session name 'rat1/day1' holds a '/'"),
            std::string::npos);
  std::ofstream(root / "clash.txt") << "same\trat1/day1/save_data_AVG.mat\nsame\trat2/other.csv\n";
  EXPECT_NE(bad_input([&] { cli::session_inputs("", (root / "clash.txt").string()); }).find("both make the session name 'same'"), std::string::npos);
}

TEST(CliPredictInputs, the_dannce_rat23_map_names_the_23_joints_and_no_eyes) {
  const io::KeypointMap m = io::read_keypoint_map(std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_rat23.json");
  ASSERT_EQ(m.source_keypoints.size(), 23u);
  EXPECT_EQ(m.source_keypoints.front(), "Snout");
  EXPECT_EQ(m.source_keypoints[6], "TailBase");
  EXPECT_EQ(m.source_keypoints.back(), "FootR");
  const std::vector<std::string> want = {"Snout", "", "", "EarL", "EarR", "HandL", "HandR", "FootL", "FootR", "TailBase"};
  for (size_t k = 0; k < want.size(); ++k) EXPECT_EQ(m.sources[k], want[k]) << io::kModelKeypoints[k];
}

// ---- the tool ------------------------------------------------------------------------------------------

// One tiny model for the whole binary (1 epoch on a short simulated dataset; what it predicts is not judged here).
const std::string& model_path() {
  static const std::string path = [] {
    const std::string data = test::temp_path("predict_data"), model = test::temp_path("predict.safetensors");
    auto s = run_cli("simulate --out " + data + " --frames 60");
    EXPECT_EQ(s.code, 0) << s.out;
    auto t = run_cli("train --data " + data + " --split D1-a --out " + model +
                     " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0 --initial-guess arap");
    EXPECT_EQ(t.code, 0) << t.out;
    return model;
  }();
  return path;
}

std::vector<int> fixture_frames() {
  static const std::vector<int> f = io::read_keypoints(kDannce, io::KeypointFormat::automatic, io::read_keypoint_map(kMap)).frames;
  return f;
}

std::string predict(const std::string& args) { return "predict --model " + model_path() + " --map " + kMap + " " + args; }

size_t files_in(const fs::path& dir) {
  size_t n = 0;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

// A std::filesystem error that no command turned into its own message (here import's --out, a name longer than the
// file system takes) is bad input: exit 2 naming the path (it was exit 1, "internal error: filesystem error: status").
TEST(CliMain, a_path_the_file_system_refuses_exits_2_naming_it) {
  const std::string out = test::temp_path(std::string(300, 'a')) + "/data";
  const auto r = run_cli("import --keypoints " + kDannce + " --map " + std::string(RATBODY_SOURCE_DIR) +
                         "/assets/maps/dannce_mouse22_markers.json --out " + out + " --fps 50 --age-weeks 12");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("ratbody import: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::string(300, 'a')), std::string::npos) << "names the path: " << r.out;
  EXPECT_NE(r.out.find("File name too long"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
}

TEST(CliPredict, version_names_the_project_version) {
  const auto r = run_cli("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(^ratbody \d+\.\d+\.\d+( \(commit [0-9a-f]{7,}(-dirty)?\))?\n$)"))) << r.out;
}

TEST(CliPredict, outputs_say_what_they_are_and_frames_picks_part_of_a_file) {
  const auto all = fixture_frames();
  ASSERT_GT(all.size(), 300u);
  const std::string range = std::to_string(all[100]) + ":" + std::to_string(all[200]);
  const std::string out = test::temp_path("pred_frames");
  const auto r = run_cli(predict("--keypoints " + kDannce + " --frames " + range + " --out " + out));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("100 frames of 1000 (--frames " + range + ")"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gives no eye_left, eye_right of the model's keypoints"), std::string::npos) << r.out;
  const io::SurfaceTrack h5 = io::read_surface_h5(out + "/surface.h5");
  ASSERT_EQ(h5.num_frames(), 100u);
  EXPECT_EQ(h5.frames.front(), all[100]);
  EXPECT_EQ(h5.frames.back(), all[199]);
  EXPECT_EQ(h5.attributes.at("source_format"), "dannce");
  EXPECT_EQ(h5.attributes.at("source_file"), fs::absolute(kDannce).lexically_normal().string());
  EXPECT_EQ(h5.attributes.at("model_file"), fs::absolute(model_path()).lexically_normal().string());
  EXPECT_EQ(h5.attributes.at("map_file"), fs::absolute(kMap).lexically_normal().string());
  EXPECT_EQ(h5.attributes.at("source_units"), "mm (checked)");
  EXPECT_EQ(h5.attributes.at("units_conversion"), "none");
  EXPECT_EQ(h5.attributes.at("up_axis_change"), "none");
  EXPECT_EQ(h5.attributes.at("frame_count"), "100");
  EXPECT_EQ(h5.attributes.at("frame_range"), range);
  EXPECT_EQ(h5.attributes.at("rat_new_to_model"), "yes");
  EXPECT_GT(std::stod(h5.attributes.at("rat_size")), 0.0);
  EXPECT_FALSE(h5.attributes.at("ratbody_version").empty());
  std::ifstream in(out + "/surface.json");
  const json j = json::parse(in);
  EXPECT_EQ(j["format"], "ratbody-surface");
  EXPECT_EQ(j["frames"]["count"], 100);
  EXPECT_EQ(j["frames"]["in_file"], 1000);
  EXPECT_EQ(j["frames"]["range"], range);
  EXPECT_EQ(j["keypoints"]["model_keypoints_not_in_map"], json({"eye_left", "eye_right"}));
  EXPECT_EQ(j["keypoints"]["up_axis"]["change"], "none");
  EXPECT_EQ(j["keypoints"]["units"]["read"], "mm");
  EXPECT_EQ(j["rat"]["new_to_model"], true);
  EXPECT_EQ(j["ratbody"]["version"], h5.attributes.at("ratbody_version"));
  EXPECT_EQ(j["outputs"]["meshes"], nullptr);
  EXPECT_FALSE(fs::exists(out + "/.predict.partial"));

  // Bad ranges: exit 2 naming --frames, nothing written.
  for (const std::string& bad : std::vector<std::string>{"300:100", "x:5", std::to_string(all.back() + 10) + ":" + std::to_string(all.back() + 20)}) {
    const std::string o = test::temp_path("pred_bad_frames");
    const auto b = run_cli(predict("--keypoints " + kDannce + " --frames " + bad + " --out " + o));
    EXPECT_EQ(b.code, 2) << bad << ": " << b.out;
    EXPECT_NE(b.out.find("--frames"), std::string::npos) << b.out;
    EXPECT_FALSE(fs::exists(o)) << bad;
  }
}

// A lab's DANNCE dataset has no eyes, so the model trained on it has 8 keypoints; predict reads the file's 10 and
// gives the model its 8 by name (it refused the model before: "keypoints differ from the model's").
TEST(CliPredict, a_model_trained_without_eyes_predicts_a_file_without_eyes) {
  const std::string data = test::temp_path("pred_import"), model = test::temp_path("pred_no_eyes.safetensors");
  auto r = run_cli("import --keypoints " + kDannce + " --map " + std::string(RATBODY_SOURCE_DIR) +
                   "/assets/maps/dannce_mouse22_markers.json --out " + data + " --fps 50 --age-weeks 12");
  ASSERT_EQ(r.code, 0) << r.out;
  r = run_cli("train --data " + data + " --split D1-a --out " + model +
              " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string out = test::temp_path("pred_no_eyes");
  r = run_cli("predict --model " + model + " --map " + kMap + " --keypoints " + kDannce + " --frames :" +
              std::to_string(fixture_frames()[20]) + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("gives no"), std::string::npos) << "the map gives every keypoint this model has: " << r.out;
  std::ifstream in(out + "/surface.json");
  const json j = json::parse(in);
  EXPECT_EQ(j["model"]["keypoints"].size(), 8u);
  EXPECT_EQ(j["frames"]["predicted"], 20);
  const io::SurfaceTrack h5 = io::read_surface_h5(out + "/surface.h5");
  EXPECT_EQ(h5.num_points(), 8u);  // SpineF, SpineM, ... as the dataset's markers
  // A model without eyes still names where each point is (its head from the nose and ears).
  ASSERT_EQ(h5.point_attributes.at("location").size(), 8u);
  ASSERT_EQ(j["point_locations"]["points"].size(), 8u);
}

// No --model: the model shipped in the library (assets/models/MODEL_CARD.md) predicts a lab's files with no training,
// says so in one line, and names itself in surface.json; the DANNCE fixture (no eyes) and the sleap-anipose one.
TEST(CliPredict, without_model_the_shipped_model_predicts_the_fixtures) {
  struct Case {
    std::string keypoints, map, options;
  };
  const std::string maps = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/";
  for (const Case& c : {Case{kDannce, maps + "dannce_mouse22.json", "--up +z --frames :" + std::to_string(fixture_frames()[12])},
                        Case{kSleap, maps + "sleap_mouse34.json", "--up -y --frames :12"}}) {
    const std::string out = test::temp_path("pred_shipped_" + fs::path(c.keypoints).stem().string());
    const auto r = run_cli("predict --map " + c.map + " --keypoints " + c.keypoints + " " + c.options + " --meshes --out " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("predict: no --model: the shipped model ratbody-sim-rat10"), std::string::npos) << r.out;
    std::ifstream in(out + "/surface.json");
    const json j = json::parse(in);
    EXPECT_EQ(j["model"]["file"], "shipped:ratbody-sim-rat10");
    EXPECT_EQ(j["model"]["points"], 157);
    EXPECT_EQ(j["frames"]["predicted"], 12) << r.out;
    const io::SurfaceTrack s = io::read_surface_h5(out + "/surface.h5");
    ASSERT_EQ(s.num_points(), 157u);
    size_t finite = 0;
    for (float v : s.xyz) finite += std::isfinite(v);
    EXPECT_EQ(finite, s.xyz.size());
    EXPECT_EQ(std::distance(fs::directory_iterator(out + "/meshes"), fs::directory_iterator{}), 12);
    // Every point says where on the body it is, in surface.json and as surface.h5's point_names attributes. The
    // shipped model's points are simulated beads named by region (d dorsal, v ventral, l lateral).
    const json& locs = j["point_locations"]["points"];
    ASSERT_EQ(locs.size(), 157u);
    ASSERT_EQ(s.point_attributes.at("location").size(), 157u);
    std::map<std::string, int> dorsal_beads, ventral_beads;
    for (size_t p = 0; p < locs.size(); ++p) {
      EXPECT_EQ(locs[p]["point"], s.point_names[p]);
      EXPECT_EQ(locs[p]["location"], s.point_attributes.at("location")[p]);
      EXPECT_EQ(locs[p]["side"], s.point_attributes.at("side")[p]);
      EXPECT_EQ(locs[p]["nearest_landmark"], s.point_attributes.at("nearest_landmark")[p]);
      const std::string side = locs[p]["side"], label = locs[p]["location"];
      EXPECT_TRUE(side == "dorsal" || side == "ventral" || side == "left lateral" || side == "right lateral") << side;
      EXPECT_EQ(label.rfind(side + ", near " + locs[p]["nearest_landmark"].get<std::string>() + " (", 0), 0u) << label;
      const std::string bead = s.point_names[p].substr(s.point_names[p].find('/') + 1);
      if (bead[0] == 'd') ++dorsal_beads[side];
      if (bead[0] == 'v') ++ventral_beads[side];
    }
    EXPECT_GT(dorsal_beads["dorsal"], 2 * (dorsal_beads["ventral"] + dorsal_beads["left lateral"] + dorsal_beads["right lateral"]));
    EXPECT_GT(ventral_beads["ventral"], 10);
    EXPECT_EQ(ventral_beads["dorsal"], 0);
  }
}

TEST(CliPredict, a_folder_with_outputs_is_refused_and_replaced_whole_with_overwrite) {
  const auto all = fixture_frames();
  const std::string out = test::temp_path("pred_overwrite");
  fs::create_directories(out);
  std::ofstream(out + "/notes.txt") << "the lab's own file";  // a folder of the user's may hold other files
  auto r = run_cli(predict("--keypoints " + kDannce + " --frames :" + std::to_string(all[20]) + " --meshes --out " + out));
  ASSERT_EQ(r.code, 0) << r.out;
  size_t valid = 0;
  const io::SurfaceTrack first = io::read_surface_h5(out + "/surface.h5");
  for (size_t f = 0; f < first.num_frames(); ++f) valid += first.is_valid(f, 0);
  EXPECT_EQ(first.num_frames(), 20u);
  EXPECT_GT(valid, 15u);
  EXPECT_EQ(files_in(out + "/meshes"), valid);
  const std::string before = test::read_file(out + "/surface.csv");
  // Again without --overwrite: refused before any work (no frame read), nothing changed.
  r = run_cli(predict("--keypoints " + kDannce + " --out " + out));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--out " + out + ": already holds predict outputs (surface.json, surface.csv, surface.h5, novelty.csv, points, meshes)"),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--overwrite"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("frames"), std::string::npos) << r.out;
  EXPECT_EQ(test::read_file(out + "/surface.csv"), before);
  // With --overwrite, 10 other frames and no meshes: none of the old outputs stay mixed in; the user's file stays.
  r = run_cli(predict("--keypoints " + kDannce + " --frames " + std::to_string(all[500]) + ":" + std::to_string(all[510]) + " --overwrite --out " + out));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(out + "/meshes"));
  const io::SurfaceTrack second = io::read_surface_h5(out + "/surface.h5");
  EXPECT_EQ(second.num_frames(), 10u);
  EXPECT_EQ(second.frames.front(), all[500]);
  EXPECT_LE(files_in(out + "/points"), 10u);  // the 20 frames' point clouds are gone
  EXPECT_EQ(test::read_file(out + "/notes.txt"), "the lab's own file");
  EXPECT_FALSE(fs::exists(out + "/.predict.partial"));
}

// A second tiny model on the same data with another seed: an ensemble's members that differ.
const std::string& second_model_path() {
  static const std::string path = [] {
    const std::string model = test::temp_path("predict_seed2.safetensors");
    model_path();  // its data
    auto t = run_cli("train --data " + test::temp_path("predict_data") + " --split D1-a --out " + model +
                     " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0 --initial-guess arap --seed 2");
    EXPECT_EQ(t.code, 0) << t.out;
    return model;
  }();
  return path;
}

// --model A,B: the mean of the members' points, each point's spread (their RMS distance from the mean, for two
// members half their distance) in surface.csv and surface.h5; the same model twice: its own points, spread 0.
TEST(CliPredict, an_ensemble_writes_the_mean_of_its_models_and_their_spread) {
  const auto all = fixture_frames();
  const std::string frames = " --frames :" + std::to_string(all[12]) + " --backend ref --keypoints " + kDannce;
  const std::string a = model_path(), b = second_model_path();
  std::map<std::string, io::SurfaceTrack> h5;
  for (const auto& [name, models] : std::vector<std::pair<std::string, std::string>>{{"a", a}, {"b", b}, {"ab", a + "," + b}, {"aa", a + "," + a}}) {
    const std::string out = test::temp_path("pred_ensemble_" + name);
    const auto r = run_cli("predict --model " + models + " --map " + kMap + frames + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    h5[name] = io::read_surface_h5(out + "/surface.h5");
    const io::SurfaceTrack csv = io::read_surface_csv(out + "/surface.csv", h5[name].point_names);
    EXPECT_EQ(csv.spread_mm.empty(), name.size() == 1) << name;
    EXPECT_EQ(h5[name].spread_mm.empty(), name.size() == 1) << name;
    std::ifstream in(out + "/surface.json");
    const json j = json::parse(in);
    if (name.size() == 2) {
      EXPECT_NE(r.out.find("an ensemble of 2 models"), std::string::npos) << r.out;
      EXPECT_EQ(j["model"]["ensemble"], 2);
      EXPECT_TRUE(j["outputs"]["spread_mm"].is_string());
      EXPECT_EQ(h5[name].attributes.at("model_file"), fs::absolute(models.substr(0, models.find(','))).lexically_normal().string() + "," +
                                                           fs::absolute(models.substr(models.find(',') + 1)).lexically_normal().string());
      for (size_t f = 0; f < csv.num_frames(); ++f)  // the CSV's rows are the HDF5 file's valid points
        for (size_t p = 0; p < csv.num_points(); ++p)
          if (csv.is_valid(f, p)) EXPECT_EQ(csv.spread_mm[f * csv.num_points() + p], h5[name].spread_mm[f * csv.num_points() + p]);
    } else {
      EXPECT_EQ(j["model"]["ensemble"], nullptr);
      EXPECT_EQ(j["outputs"]["spread_mm"], nullptr);
    }
  }
  const size_t N = h5["a"].num_points();
  ASSERT_EQ(h5["ab"].xyz.size(), h5["a"].xyz.size());
  EXPECT_EQ(h5["aa"].xyz, h5["a"].xyz) << "the same model twice predicts as the model";
  size_t checked = 0;
  double largest = 0;
  for (size_t f = 0; f < h5["a"].num_frames(); ++f)
    for (size_t j = 0; j < N; ++j) {
      if (!h5["a"].is_valid(f, j)) continue;
      EXPECT_EQ(h5["aa"].spread_mm[f * N + j], 0.0f);
      double d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const size_t i = (f * N + j) * 3 + c;
        const double pa = h5["a"].xyz[i], pb = h5["b"].xyz[i];
        EXPECT_NEAR(h5["ab"].xyz[i], (pa + pb) / 2, 1e-4) << "frame " << f << " point " << j;
        d2 += (pa - pb) * (pa - pb);
      }
      // Two members at distance d from each other are d/2 from their mean: sqrt((d²/4 + d²/4) / 2) = d/2.
      EXPECT_NEAR(h5["ab"].spread_mm[f * N + j], std::sqrt(d2) / 2, 1e-4) << "frame " << f << " point " << j;
      largest = std::max(largest, std::sqrt(d2) / 2);
      ++checked;
    }
  EXPECT_GT(checked, 6 * N);
  EXPECT_GT(largest, 0.01) << "two seeds make models that differ";

  // Members with other points (the shipped model's 157 against the test model's): exit 2 naming the file, nothing written.
  const std::string shipped = std::string(RATBODY_SOURCE_DIR) + "/assets/models/ratbody-sim-rat10.safetensors", out = test::temp_path("pred_ensemble_bad");
  const auto r = run_cli("predict --model " + a + "," + shipped + " --map " + kMap + frames + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--model " + shipped + ": its"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out + "/surface.csv"));
}

TEST(CliPredict, an_out_that_cannot_be_made_fails_before_any_work) {
  const std::string file = test::write_text("pred_a_file", "not a folder");
  for (const std::string& out : std::vector<std::string>{file + "/out", file}) {
    const auto r = run_cli(predict("--keypoints " + kDannce + " --out " + out));
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("--out " + out + ": "), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("frames"), std::string::npos) << "no keypoint file was read: " << r.out;
  }
}

TEST(CliPredict, the_up_axis_refusal_suggests_up_plus_z) {
  const std::string out = test::temp_path("pred_up");
  const auto r = run_cli("predict --model " + model_path() + " --map " + std::string(RATBODY_SOURCE_DIR) +
                         "/assets/maps/sleap_mouse34.json --keypoints " + kSleap + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--up -y"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("say so: --up +z"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

// ---- many sessions -------------------------------------------------------------------------------------

// Four sessions: the DANNCE fixture under four folders (so they share a file name), listed in a text file.
std::string session_list() {
  static const std::string list = [] {
    const fs::path root = test::temp_path("sessions");
    std::string text = "# four sessions of one rat\n";
    for (const char* day : {"day1", "day2", "day3", "day4"}) {
      fs::create_directories(root / day);
      fs::copy_file(kDannce, root / day / "save_data_AVG.mat", fs::copy_options::overwrite_existing);
      text += std::string(day) + "/save_data_AVG.mat\n";
    }
    std::ofstream(root / "sessions.txt") << text;
    return (root / "sessions.txt").string();
  }();
  return list;
}

std::string sharded(const std::string& shard, const std::string& out) {
  return predict("--sessions " + session_list() + " --shard " + shard + " --frames :" + std::to_string(fixture_frames()[10]) +
                 " --meshes --out " + out);
}

// Every file under `dir`, by its path from `dir`, with its bytes.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> t;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) t[e.path().lexically_relative(dir).string()] = test::read_file(e.path());
  return t;
}

TEST(CliPredict, bad_shards_and_maps_exit_2_naming_them_and_write_nothing) {
  const std::string out = test::temp_path("pred_bad_shard");
  for (const char* shard : {"4/4", "-1/4", "1/0", "one/4"}) {
    const auto r = run_cli(predict("--sessions " + session_list() + " --shard " + shard + " --out " + out));
    EXPECT_EQ(r.code, 2) << shard << ": " << r.out;
    EXPECT_NE(r.out.find("--shard"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out)) << shard;
  }
  // A map that gives two of the model's keypoints.
  std::ifstream in(kMap);
  json m = json::parse(in);
  for (const char* k : {"ear_left", "ear_right", "paw_front_left", "paw_front_right", "paw_back_left", "paw_back_right"}) m["keypoints"][k] = nullptr;
  const std::string thin = test::write_text("thin_map.json", m.dump());
  const auto r = run_cli("predict --model " + model_path() + " --map " + thin + " --sessions " + session_list() + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--map " + thin + ": gives 2 of the model's keypoints (nose, tail_base)"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliPredict, a_killed_and_restarted_sharded_run_ends_with_the_bytes_of_an_uninterrupted_one) {
  // Uninterrupted: shard 0 of 2 (sessions day1, day3), then shard 1 (day2, day4).
  const std::string whole = test::temp_path("pred_whole"), killed = test::temp_path("pred_killed");
  auto r = run_cli(sharded("0/2", whole));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 sessions of 4 in shard 0/2: 2 to predict, 0 already complete"), std::string::npos) << r.out;
  r = run_cli(sharded("1/2", whole));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto expected = tree(whole);
  for (const char* s : {"day1", "day2", "day3", "day4"}) {
    EXPECT_TRUE(expected.count(std::string(s) + "_save_data_AVG/surface.json")) << s;
    EXPECT_EQ(files_in(fs::path(whole) / (std::string(s) + "_save_data_AVG") / "meshes"), 10u) << s;
  }

  // Shard 0 again, as a child process killed with SIGKILL while its second session (day3) is being written.
  const std::string cmd = std::string(RATBODY_CLI_PATH) + " " + sharded("0/2", killed);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const fs::path partial = fs::path(killed) / "day3_save_data_AVG.partial";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (!fs::exists(partial) && std::chrono::steady_clock::now() < deadline && waitpid(pid, nullptr, WNOHANG) == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the job ended before it was killed";
  // What it left: day1 complete, day3 only as a .partial folder, nothing else that looks like a session.
  EXPECT_TRUE(fs::exists(fs::path(killed) / "day1_save_data_AVG/surface.json"));
  EXPECT_FALSE(fs::exists(fs::path(killed) / "day3_save_data_AVG"));
  EXPECT_TRUE(fs::exists(partial));

  // Restarted: day1 is skipped, day3 redone; then the other shard.
  r = run_cli(sharded("0/2", killed));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 sessions of 4 in shard 0/2: 1 to predict, 1 already complete (skipped)"), std::string::npos) << r.out;
  r = run_cli(sharded("1/2", killed));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto got = tree(killed);
  ASSERT_EQ(got.size(), expected.size());
  for (const auto& [path, bytes] : expected) {
    ASSERT_TRUE(got.count(path)) << path;
    EXPECT_TRUE(got.at(path) == bytes) << path << " differs";
  }
  for (const auto& e : fs::directory_iterator(killed)) EXPECT_EQ(e.path().extension(), "") << e.path();

  // Done: every session is skipped, without loading the model; other options are refused for a complete folder.
  r = run_cli(sharded("1/2", killed));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("0 to predict, 2 already complete"), std::string::npos) << r.out;
  r = run_cli(predict("--sessions " + session_list() + " --shard 1/2 --out " + killed));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("was predicted with other options (frames was"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace ratbody
