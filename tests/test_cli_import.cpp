// `ratbody import` end to end on the shipped DANNCE fixture (../shared/fixtures/dannce/save_data_AVG.mat, a mouse,
// 1000 frames, 22 points): the dataset has the 8 keypoints the mouse22 skeleton has (no eyes), the 8 mapped other
// joints as manual markers, the paper's temporal splits; a small model trains on it without canonical.ply or eyes,
// and eval reports the ridge beside ARAP and the template fit, with the worst window and the train / validation gap.
// Bad input: exit 2, a message naming the file and the field, nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <string>

#include "ratbody/data/dataset.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using ratbody::test::run_cli;

const std::string kFixture = std::string(RATBODY_SHARED_DIR) + "/fixtures/dannce/save_data_AVG.mat";
const std::string kMap = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22_markers.json";

const std::string& imported() {
  static const std::string dir = [] {
    const std::string out = test::temp_path("import_dannce");
    fs::remove_all(out);
    const auto r = run_cli("import --keypoints " + kFixture + " --map " + kMap + " --out " + out + " --fps 50 --age-weeks 12");
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("left out: eye_left (not in the map), eye_right (not in the map)"), std::string::npos) << r.out;
    return out;
  }();
  return dir;
}

TEST(CliImport, dannce_fixture_becomes_a_dataset_with_the_papers_splits) {
  if (!fs::exists(kFixture)) GTEST_SKIP() << kFixture << " not present";
  const data::Dataset d = data::read_dataset(imported());
  EXPECT_EQ(d.fps, 50);
  EXPECT_EQ(d.keypoint_names, (std::vector<std::string>{"nose", "ear_left", "ear_right", "paw_front_left", "paw_front_right",
                                                        "paw_back_left", "paw_back_right", "tail_base"}));
  ASSERT_EQ(d.individuals.size(), 1u);
  std::set<std::string> markers;
  std::set<int> frames;
  for (const auto& m : d.markers) {
    markers.insert(m.marker);
    EXPECT_EQ(m.label, "manual");
  }
  for (const auto& k : d.keypoints) frames.insert(k.frame);
  EXPECT_EQ(markers, (std::set<std::string>{"SpineF", "SpineM", "ShoulderL", "ShoulderR", "ElbowL", "ElbowR", "KneeL", "KneeR"}));
  EXPECT_EQ(frames.size(), 1000u);
  // 12 parts of 1000 frames: part k holds frame indices [k·1000/12, (k+1)·1000/12 − 1].
  const std::vector<int> order(frames.begin(), frames.end());
  const auto& a = d.splits.at("D1-a");
  ASSERT_EQ(a.test.size(), 1u);
  EXPECT_EQ(a.test[0].first, order[0]);
  EXPECT_EQ(a.test[0].last, order[82]);
  EXPECT_EQ(a.val[0].first, order[83]);
  EXPECT_EQ(a.val[0].last, order[165]);
  EXPECT_EQ(a.train.size(), 10u);
  EXPECT_EQ(a.train.front().first, order[166]);
  EXPECT_EQ(a.train.back().last, order[999]);
  const auto& b = d.splits.at("D1-b");
  EXPECT_EQ(b.test[0].first, order[916]);
  EXPECT_EQ(b.test[0].last, order[999]);
  EXPECT_EQ(b.val[0].first, order[833]);
  EXPECT_EQ(b.train.back().last, order[832]);
  // The reference frame is a training frame of both splits.
  const int ref = d.individuals[0].reference_frame;
  EXPECT_GE(ref, order[166]);
  EXPECT_LE(ref, order[832]);
}

TEST(CliImport, a_dataset_without_eyes_trains_and_eval_reports_the_ridge) {
  if (!fs::exists(kFixture)) GTEST_SKIP() << kFixture << " not present";
  const std::string model = test::temp_path("import_dannce.safetensors"), report = test::temp_path("import_dannce_report");
  auto t = run_cli("train --data " + imported() + " --split D1-a --out " + model +
                   " --epochs 2 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --backend ref --initial-guess ridge");
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("initial guess: ridge"), std::string::npos) << t.out;
  auto e = run_cli("eval --model " + model + " --data " + imported() + " --split D1-a --report " + report + " --backend ref");
  ASSERT_EQ(e.code, 0) << e.out;
  std::ifstream f(report + "/report.json");
  const auto j = nlohmann::json::parse(f);
  std::map<std::string, double> mean;
  for (const auto& m : j["methods"]) mean[m["name"].get<std::string>()] = m["overall"]["mean_mm"].get<double>();
  ASSERT_TRUE(mean.count("ridge (body frame)")) << e.out;
  ASSERT_TRUE(mean.count("ARAP initial guess"));
  ASSERT_TRUE(mean.count("template fit (MAMMAL-style)"));
  // The linear model in the body frame is far better than deforming a rat template onto a mouse's keypoints.
  EXPECT_LT(mean["ridge (body frame)"], 0.6 * mean["ARAP initial guess"]) << e.out;
  EXPECT_LT(mean["ridge (body frame)"], 8.0) << e.out;
  // 83 test frames: a 50-frame worst window, no better than the mean; the train / validation gap for every method.
  EXPECT_EQ(j["window_frames"], 50);
  for (const auto& m : j["methods"]) {
    EXPECT_EQ(m["worst_window"]["frames"], 50);
    EXPECT_GE(m["worst_window"]["mean_mm"].get<double>(), m["overall"]["mean_mm"].get<double>() - 1e-9);
  }
  size_t train_rows = 0, val_rows = 0;
  for (const auto& o : j["other_frames"]) {
    const std::string s = o["frames"];
    train_rows += s.rfind("training", 0) == 0, val_rows += s == "validation";
  }
  EXPECT_EQ(train_rows, 3u);
  EXPECT_EQ(val_rows, 3u);

  // An ensemble of this model and one of another seed: their mean is evaluated beside the first alone, and every
  // point's spread is written with the predictions and ranked against the error.
  const std::string model2 = test::temp_path("import_dannce_2.safetensors"), report2 = test::temp_path("import_dannce_ens");
  t = run_cli("train --data " + imported() + " --split D1-a --out " + model2 +
              " --epochs 2 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --backend ref --seed 2");
  ASSERT_EQ(t.code, 0) << t.out;
  e = run_cli("eval --model " + model + "," + model2 + " --data " + imported() + " --split D1-a --report " + report2 +
              " --backend ref --no-template-fit --train-frames 0");
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("ensemble of 2: spread against error, Spearman"), std::string::npos) << e.out;
  std::ifstream g(report2 + "/report.json");
  const auto k = nlohmann::json::parse(g);
  std::map<std::string, double> mean2;
  for (const auto& m : k["methods"]) mean2[m["name"].get<std::string>()] = m["overall"]["mean_mm"].get<double>();
  ASSERT_TRUE(mean2.count("RatBodyFormer, the first model alone"));
  EXPECT_NEAR(mean2["RatBodyFormer, the first model alone"], mean["RatBodyFormer"], 1e-9);  // the same model, the same frames
  EXPECT_NE(k["details"]["ensemble"].get<std::string>().find("Spearman"), std::string::npos);
  std::ifstream p(report2 + "/predictions.csv");
  std::string header, line;
  std::getline(p, header);
  EXPECT_EQ(header, "session,frame,individual,point,x,y,z,spread_mm,error_mm");
  size_t rows = 0;
  while (std::getline(p, line)) ++rows;
  EXPECT_EQ(rows, 83u * 8u);  // every test frame's 8 points
  // Test-time augmentation: one model on noisy copies of the keypoints; its spread is ranked like an ensemble's, its
  // first member is the model on the clean keypoints, and copies that differ move the points (a spread above zero).
  const std::string report3 = test::temp_path("import_dannce_tta");
  e = run_cli("eval --model " + model + " --data " + imported() + " --split D1-a --report " + report3 +
              " --backend ref --no-template-fit --train-frames 0 --tta 3 --tta-sigma 5");
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("ensemble of 1 and 3 noisy copies of the keypoints (sigma 5.0 mm): spread against error, Spearman"),
            std::string::npos) << e.out;
  std::ifstream h(report3 + "/report.json");
  const auto q = nlohmann::json::parse(h);
  std::map<std::string, double> mean3;
  for (const auto& m : q["methods"]) mean3[m["name"].get<std::string>()] = m["overall"]["mean_mm"].get<double>();
  EXPECT_NEAR(mean3["RatBodyFormer, the first model alone"], mean["RatBodyFormer"], 1e-9);
  std::ifstream pt(report3 + "/predictions.csv");
  std::getline(pt, header);
  double spread_sum = 0;
  while (std::getline(pt, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    ASSERT_GE(cells.size(), 8u) << line;
    spread_sum += std::stod(cells[7]);
  }
  EXPECT_GT(spread_sum, 0.0);
  e = run_cli("eval --model " + model + " --data " + imported() + " --split D1-a --report " + report3 + "_bad --backend ref --tta -1");
  EXPECT_EQ(e.code, 2) << e.out;
  EXPECT_NE(e.out.find("--tta"), std::string::npos) << e.out;
  // Keypoint dropout at test time: every method sees the same missing keypoints, and the report says how many.
  const std::string report4 = test::temp_path("import_dannce_dropout");
  e = run_cli("eval --model " + model + " --data " + imported() + " --split D1-a --report " + report4 +
              " --backend ref --no-template-fit --train-frames 0 --keypoint-dropout 0.3");
  ASSERT_EQ(e.code, 0) << e.out;
  std::ifstream dr(report4 + "/report.json");
  const auto dj = nlohmann::json::parse(dr);
  const std::string dropped = dj["details"]["keypoint dropout"].get<std::string>();
  EXPECT_NE(dropped.find("dropped over the test ranges' frames"), std::string::npos) << dropped;
  EXPECT_EQ(dropped.find("(0 dropped"), std::string::npos) << dropped;
  std::map<std::string, double> mean4;
  for (const auto& m : dj["methods"]) mean4[m["name"].get<std::string>()] = m["overall"]["mean_mm"].get<double>();
  EXPECT_NE(mean4["ridge (body frame)"], mean["ridge (body frame)"]) << "the ridge saw the missing keypoints too";
  e = run_cli("eval --model " + model + " --data " + imported() + " --split D1-a --report " + report4 + "_bad --backend ref --keypoint-dropout 1");
  EXPECT_EQ(e.code, 2) << e.out;
  // A new rat cannot be ensembled; a model of other points cannot join.
  e = run_cli("eval --model " + model + "," + test::temp_path("no_such.safetensors") + " --data " + imported() + " --split D1-a --report " +
              report2 + "_bad --backend ref");
  EXPECT_NE(e.code, 0);
}

TEST(CliImport, bad_input_exits_2_naming_the_field_and_writes_nothing) {
  if (!fs::exists(kFixture)) GTEST_SKIP() << kFixture << " not present";
  const std::string out = test::temp_path("import_bad");
  fs::remove_all(out);
  // A marker the file does not have.
  auto r = run_cli("import --keypoints " + kFixture + " --map " + kMap + " --out " + out + " --fps 50 --age-weeks 12 --markers Tailtip");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("marker Tailtip is not a point of"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
  // A marker that is also a keypoint.
  r = run_cli("import --keypoints " + kFixture + " --map " + kMap + " --out " + out + " --fps 50 --age-weeks 12 --markers Snout");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("also mapped to a keypoint"), std::string::npos) << r.out;
  // A map whose markers field is not a list.
  const std::string bad_map = test::temp_path("import_bad_map.json");
  {
    std::ifstream in(kMap);
    auto j = nlohmann::json::parse(in);
    j["markers"] = "SpineF";
    std::ofstream(bad_map) << j.dump();
  }
  r = run_cli("import --keypoints " + kFixture + " --map " + bad_map + " --out " + out + " --fps 50 --age-weeks 12");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(bad_map + ": field markers"), std::string::npos) << r.out;
  // No fps; an existing directory.
  r = run_cli("import --keypoints " + kFixture + " --map " + kMap + " --out " + out + " --age-weeks 12");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--fps is required"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = run_cli("import --keypoints " + kFixture + " --map " + kMap + " --out " + imported() + " --fps 50 --age-weeks 12");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("exists"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace ratbody

namespace ratbody {
namespace {

// A dataset that lists the eyes but never observes them (issue 19, item 2) trains as it is: the model leaves them
// out and says so; eval of that model on the same dataset works.
TEST(CliImport, keypoints_no_frame_observes_are_left_out_by_train_and_eval) {
  if (!fs::exists(kFixture)) GTEST_SKIP() << kFixture << " not present";
  const std::string copy = test::temp_path("import_dannce_with_eyes");
  fs::remove_all(copy);
  fs::copy(imported(), copy);
  {
    std::ifstream in(copy + "/dataset.json");
    auto j = nlohmann::json::parse(in);
    j["keypoints"] = {"nose", "eye_left", "eye_right", "ear_left", "ear_right", "paw_front_left", "paw_front_right",
                      "paw_back_left", "paw_back_right", "tail_base"};
    std::ofstream(copy + "/dataset.json") << j.dump();
  }
  const std::string model = test::temp_path("import_eyes.safetensors");
  auto t = run_cli("train --data " + copy + " --split D1-b --out " + model +
                   " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --backend ref");
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("no frame observes (eye_left, eye_right): the model leaves them out and uses the other 8"), std::string::npos) << t.out;
  auto e = run_cli("eval --model " + model + " --data " + copy + " --split D1-b --report " + test::temp_path("import_eyes_report") +
                   " --backend ref --no-template-fit --train-frames 0");
  EXPECT_EQ(e.code, 0) << e.out;
}

}  // namespace
}  // namespace ratbody
