// The dataset: `simulate` writes what the strict reader loads; the same seed gives the same bytes; the format
// round-trips; a malformed file of each kind gets an error naming the file and the line or field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include <opencv2/imgcodecs.hpp>

#include "support/files.hpp"
#include "ratbody/error.hpp"
#include "ratbody/sim/dataset.hpp"
#include "ratbody/sim/simulate.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "sim/individual.hpp"

using namespace ratbody;
using namespace ratbody::sim;
using ratbody::test::read_file;
namespace fs = std::filesystem;

namespace {

// Removes this process's scratch folder when the tests are done.
struct ScratchCleanup {
  ~ScratchCleanup() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("ratbody_test_sim_dataset_" + std::to_string(::getpid())), ec);
  }
} cleanup;

fs::path scratch(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("ratbody_test_sim_dataset_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

// Every file under a directory, by relative path, with its bytes.
std::map<std::string, std::string> tree(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = read_file(e.path());
  return out;
}

const fs::path& small_dataset() {
  static fs::path dir = [] {
    fs::path d = scratch("small");
    SimulateOptions o;
    o.out = d.string();
    o.frames = 36;
    o.seed = 7;
    simulate(o);
    return d;
  }();
  return dir;
}

}  // namespace

TEST(SimDataset, SimulateWritesWhatTheReaderLoads) {
  const fs::path& d = small_dataset();
  Dataset ds = read_dataset(d.string());
  EXPECT_EQ(ds.keypoint_names.size(), 10u);
  EXPECT_EQ(ds.keypoint_names.front(), "nose");
  EXPECT_EQ(ds.keypoint_names.back(), "tail_base");
  ASSERT_EQ(ds.individuals.size(), 2u);
  EXPECT_EQ(ds.individuals[0].age_weeks, 7);
  EXPECT_EQ(ds.individuals[1].age_weeks, 11);
  EXPECT_EQ(ds.keypoints.size(), 2u * 36 * 10);
  std::set<std::string> labels, manual_ids;
  for (const auto& m : ds.markers) {
    labels.insert(m.label);
    if (m.label == "manual" && m.individual == "rat_7w") manual_ids.insert(m.marker);
  }
  EXPECT_EQ(labels, (std::set<std::string>{"manual", "unlabelled"}));
  EXPECT_GT(manual_ids.size(), 30u);  // most of the 58 beads are seen by two cameras at some manual frame
  EXPECT_LE(manual_ids.size(), 58u);
  for (const char* s : {"D1-a", "D1-b", "D1-c", "D1-d", "D2-a", "D2-b"}) EXPECT_TRUE(ds.splits.count(s)) << s;
  // D1-a: test part 1, val part 2, train parts 3-12 of the 7 week rat's session.
  const Split& a = ds.splits.at("D1-a");
  ASSERT_EQ(a.test.size(), 1u);
  EXPECT_EQ(a.test[0].first, 0);
  EXPECT_EQ(a.test[0].last, 2);
  EXPECT_EQ(a.val[0].first, 3);
  EXPECT_EQ(a.train[0].first, 6);
  EXPECT_EQ(a.train[0].last, 35);
  const Split& b = ds.splits.at("D1-b");
  EXPECT_EQ(b.test[0].first, 33);
  EXPECT_EQ(b.train[0].last, 29);
  EXPECT_EQ(ds.splits.at("D2-a").test.size(), 2u);
  ASSERT_TRUE(ds.calibration.has_value());
  EXPECT_EQ(ds.calibration->cameras.size(), 15u);
  EXPECT_TRUE(fs::exists(frame_image_path(d.string(), "masks", "s07w", "cam00", 0)));
  EXPECT_TRUE(fs::exists(frame_image_path(d.string(), "masks", "s11w", "cam14", 35)));
  EXPECT_TRUE(fs::exists(d / "canonical.ply") || ds.individuals[0].reference_frame >= 36);
}

TEST(SimDataset, SameSeedSameBytesOtherSeedOtherBytes) {
  SimulateOptions o;
  o.frames = 36;
  o.seed = 7;
  o.out = scratch("again").string();
  simulate(o);
  auto a = tree(small_dataset()), b = tree(o.out);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [path, bytes] : a) EXPECT_TRUE(b.count(path) && b[path] == bytes) << path;
  o.seed = 8;
  o.out = scratch("other").string();
  simulate(o);
  auto c = tree(o.out);
  EXPECT_NE(a["keypoints.csv"], c["keypoints.csv"]);
}

TEST(SimDataset, FormatRoundTrips) {
  Dataset d = read_dataset(small_dataset().string());
  fs::path out = scratch("roundtrip");
  write_dataset(out.string(), d);
  for (const char* f : {"dataset.json", "individuals.csv", "keypoints.csv", "markers.csv", "splits.json", "calibration.toml"})
    EXPECT_EQ(read_file(out / f), read_file(small_dataset() / f)) << f;
  // A hand-made dataset with an arbitrary keypoint set and a semi_auto row.
  Dataset h;
  h.fps = 30;
  h.keypoint_names = {"snout", "tail"};
  h.individuals = {{"r1", 8.5, "S1", 3}};
  h.keypoints = {{"S1", 3, "r1", "snout", 1.5, -2.25, 3}, {"S1", 3, "r1", "tail", -100, 0, 10.125}};
  h.markers = {{"S1", 3, "r1", "b7", 0, 1, 2, "semi_auto"}, {"S1", 4, "r1", "", 5, 6, 7, "unlabelled"}};
  h.splits["x"] = {{{"S1", 0, 10}}, {}, {{"S1", 11, 20}}, {}};
  fs::path hp = scratch("hand");
  write_dataset(hp.string(), h);
  Dataset back = read_dataset(hp.string());
  EXPECT_EQ(back.fps, 30);
  EXPECT_EQ(back.keypoint_names, h.keypoint_names);
  ASSERT_EQ(back.keypoints.size(), 2u);
  EXPECT_DOUBLE_EQ(back.keypoints[1].z, 10.125);
  EXPECT_EQ(back.markers[0].label, "semi_auto");
  EXPECT_EQ(back.markers[1].marker, "");
  EXPECT_EQ(back.splits["x"].test[0].last, 20);
  EXPECT_FALSE(back.calibration.has_value());
}

TEST(SimDataset, AMalformedFileOfEachKindNamesFileAndLine) {
  fs::path good = scratch("good");
  Dataset h;
  h.keypoint_names = {"nose", "tail_base"};
  h.individuals = {{"r1", 7, "S1", 0}};
  h.keypoints = {{"S1", 0, "r1", "nose", 1, 2, 3}, {"S1", 1, "r1", "nose", 1, 2, 3}};
  h.markers = {{"S1", 0, "r1", "m1", 0, 1, 2, "manual"}, {"S1", 1, "r1", "", 0, 1, 2, "unlabelled"}};
  h.splits["D"] = {{{"S1", 0, 1}}, {}, {}, {}};
  write_dataset(good.string(), h);
  ASSERT_NO_THROW(read_dataset(good.string()));
  int n = 0;
  auto expect_error = [&](const std::string& file, const std::string& from, const std::string& to, const std::string& needle) {
    fs::path bad = scratch("bad" + std::to_string(n++));
    fs::copy(good, bad, fs::copy_options::recursive);
    std::string s = read_file(bad / file);
    size_t at = s.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    spit(bad / file, s);
    try {
      read_dataset(bad.string());
      ADD_FAILURE() << "no error for " << file << ": " << needle;
    } catch (const InputError& e) {
      std::string what = e.what();
      EXPECT_NE(what.find((bad / file).string()), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expect_error("dataset.json", "\"version\": 1", "\"version\": 1,,", ".json:");  // syntax: the line is named
  expect_error("dataset.json", "\"version\": 1", "\"version\": 2", "version");
  expect_error("dataset.json", "\"units\": \"mm\"", "\"units\": \"m\"", "units");
  expect_error("individuals.csv", "r1,7,S1,0", "r1,seven,S1,0", "individuals.csv:2: age_weeks: 'seven' is not a number");
  expect_error("individuals.csv", "individual,age", "individul,age", "individuals.csv:1: header");
  expect_error("keypoints.csv", "S1,1,r1,nose", "S1,1,r1,nosee", "keypoints.csv:3: keypoint 'nosee' is not in dataset.json");
  expect_error("keypoints.csv", "S1,1,r1,nose,1.000", "S1,-1,r1,nose,1.000", "keypoints.csv:3: frame");
  expect_error("keypoints.csv", "S1,1,r1,nose,1.000,2.000,3.000", "S1,1,r1,nose,1.000,2.000", "keypoints.csv:3: 6 fields");
  expect_error("keypoints.csv", "S1,1,r1,nose", "S1,0,r1,nose", "keypoints.csv:3: duplicate row");
  expect_error("markers.csv", ",manual", ",manually", "markers.csv:2: label 'manually'");
  expect_error("markers.csv", "S1,1,r1,,", "S1,1,r1,m9,", "markers.csv:3: an unlabelled row has no marker id");
  expect_error("markers.csv", "S1,0,r1,m1,", "S1,0,r2,m1,", "markers.csv:2: individual 'r2'");
  expect_error("splits.json", "\"session\": \"S1\"", "\"session\": \"S9\"", "D.train[0].session");
  expect_error("splits.json", "\"train\"", "\"trian\"", "unknown field 'trian'");
  expect_error("splits.json", "{", "{{", "splits.json:1:");
}

TEST(SimDataset, ContactSheetIsWritten) {
  fs::path p = scratch("sheet.png");
  SimulateOptions o;
  o.seed = 1;
  contact_sheet(o, 5, p.string());
  EXPECT_GT(fs::file_size(p), 10000u);
  EXPECT_THROW(contact_sheet(o, 100000, p.string()), InputError);
}

TEST(SimDataset, KeypointNoiseIsConfigurable) {
  SimulateOptions o;
  o.frames = 12;
  o.seed = 7;
  const std::string clean = scratch("kp0").string(), noisy = scratch("kp2").string();
  o.out = clean;
  simulate(o);
  o.keypoint_noise_mm = 2.0;
  o.out = noisy;
  simulate(o);
  Dataset a = read_dataset(clean), b = read_dataset(noisy);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  double ss = 0;
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    ASSERT_EQ(a.keypoints[i].keypoint, b.keypoints[i].keypoint);
    ss += std::pow(a.keypoints[i].x - b.keypoints[i].x, 2) + std::pow(a.keypoints[i].y - b.keypoints[i].y, 2) +
          std::pow(a.keypoints[i].z - b.keypoints[i].z, 2);
  }
  double sigma = std::sqrt(ss / (3.0 * a.keypoints.size()));
  EXPECT_NEAR(sigma, 2.0, 0.25);
}

TEST(SimDataset, DepthMapsAgreeWithMasks) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 1);  // OpenCV reads EXR only when asked to
  SimulateOptions o;
  o.frames = 2;
  o.depth = true;
  o.out = scratch("depth").string();
  simulate(o);
  std::string mask_path = frame_image_path(o.out, "masks", "s07w", "cam03", 1);
  std::string depth_path = frame_image_path(o.out, "depth", "s07w", "cam03", 1);
  depth_path = depth_path.substr(0, depth_path.size() - 4) + ".exr";
  cv::Mat mask = cv::imread(mask_path, cv::IMREAD_UNCHANGED), depth = cv::imread(depth_path, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(mask.empty());
  ASSERT_FALSE(depth.empty());
  ASSERT_EQ(depth.type(), CV_32FC1);
  int on = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      float d = depth.at<float>(y, x);
      if (mask.at<std::uint8_t>(y, x)) {
        ++on;
        EXPECT_GT(d, 100.0f);  // the rat is 100-700 mm from a dome camera
        EXPECT_LT(d, 700.0f);
      } else {
        EXPECT_EQ(d, 0.0f);
      }
    }
  EXPECT_GT(on, 20);
}

TEST(SimDataset, KeypointDropoutIsSeededAndFollowsOcclusion) {
  SimulateOptions o;
  o.frames = 30;
  o.seed = 7;
  o.width = 80, o.height = 60;
  o.keypoint_dropout = 0.2;
  const std::string a_dir = scratch("drop_a").string(), b_dir = scratch("drop_b").string();
  o.out = a_dir;
  simulate(o);
  o.out = b_dir;
  simulate(o);
  EXPECT_EQ(read_file(fs::path(a_dir) / "keypoints.csv"), read_file(fs::path(b_dir) / "keypoints.csv"));  // seeded
  Dataset d = read_dataset(a_dir);
  const size_t all = 2u * 30 * 10;
  std::map<std::string, int> kept;
  for (const auto& k : d.keypoints) ++kept[k.keypoint];
  // Missing rows, not all: at least 20 % and at most 60 % (hidden keypoints go missing more often).
  EXPECT_LT(d.keypoints.size(), all * 8 / 10);
  EXPECT_GT(d.keypoints.size(), all * 4 / 10);
  // The paws, under the body, are hidden from more cameras than the ears on top of the head.
  EXPECT_LT(kept["paw_back_left"] + kept["paw_back_right"], kept["ear_left"] + kept["ear_right"]);
  EXPECT_THROW(
      [] {
        SimulateOptions bad;
        bad.out = scratch("drop_bad").string();
        bad.keypoint_dropout = 1.5;
        simulate(bad);
      }(),
      InputError);
}

TEST(SimDataset, CanonicalPlyIsTheWeldedTemplateInTheReferencePose) {
  // A session long enough for a full rear (the reference pose), at a tiny resolution: only the mesh matters.
  SimulateOptions o;
  o.seed = 3;
  o.width = 16, o.height = 16;
  o.out = scratch("canonical").string();
  simulate(o);
  Dataset d = read_dataset(o.out);
  geom::Mesh m = geom::read_ply((fs::path(o.out) / "canonical.ply").string());
  const Rig& rig = rodent_rig();
  // The welded skin: one vertex per distinct bind position, its faces, no open seam (every edge in two faces
  // or more: the model's skin has a few edges where two folds meet).
  ASSERT_EQ(m.num_vertices(), static_cast<int>(rig.skin.vertices.size()));
  ASSERT_EQ(m.num_faces(), static_cast<int>(rig.skin.faces.size()));
  std::map<std::pair<int, int>, int> edges;
  for (int f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(m.F(f, k), rig.skin.faces[f][k]);
    for (int k = 0; k < 3; ++k) {
      int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  int folds = 0;
  for (const auto& [e, n] : edges) {
    ASSERT_GE(n, 2) << "open edge " << e.first << "-" << e.second;
    folds += n > 2;
  }
  EXPECT_LT(folds, 20);
  std::set<std::tuple<double, double, double>> bind;
  for (const auto& v : rig.skin.vertices) bind.insert({v.x(), v.y(), v.z()});
  EXPECT_EQ(bind.size(), rig.skin.vertices.size());
  if (std::getenv("RATBODY_PRINT_MESH")) std::printf("%zu edges, %d in more than two faces\n", edges.size(), folds);
  // It is the first marker-bearing rat (7 w) in its reference frame: its keypoints.csv rows there are the
  // mesh's keypoint vertices (written with three decimals).
  ASSERT_FALSE(d.individuals.empty());
  const IndividualRow& rat = d.individuals.front();
  EXPECT_EQ(rat.age_weeks, 7);
  ASSERT_GT(rat.reference_frame, 0);  // a full rear was found
  std::map<std::string, Eigen::Vector3d> kp;
  for (const auto& k : d.keypoints)
    if (k.individual == rat.individual && k.session == rat.reference_session && k.frame == rat.reference_frame)
      kp[k.keypoint] = Eigen::Vector3d(k.x, k.y, k.z);
  ASSERT_EQ(kp.size(), 10u);
  const auto& names = keypoint_names();
  for (size_t i = 0; i < names.size(); ++i) {
    Eigen::Vector3d v = m.V.row(keypoint_vertices()[i]).transpose();
    EXPECT_LT((v - kp[names[i]]).norm(), 1e-3) << names[i];
  }
  // The reference pose: up on the hind feet, nose high, front paws off the floor.
  EXPECT_GT(kp["nose"].z(), 100.0);
  EXPECT_LT(std::max(kp["paw_back_left"].z(), kp["paw_back_right"].z()), 15.0);
  EXPECT_GT(std::min(kp["paw_front_left"].z(), kp["paw_front_right"].z()), 30.0);
  EXPECT_GT(m.V.col(2).minCoeff(), -1.5);  // on the floor, not under it
}
