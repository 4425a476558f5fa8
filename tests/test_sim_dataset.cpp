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
#include "ratbody/data/dataset.hpp"
#include "ratbody/sim/simulate.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "sim/behaviour.hpp"
#include "sim/dome.hpp"
#include "sim/individual.hpp"
#include "sim/observe.hpp"
#include "sim/seeds.hpp"

using namespace ratbody;
using namespace ratbody::sim;
using namespace ratbody::data;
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

TEST(SimDataset, ASessionShorterThanTwelveFramesIsReadBack) {
  // Its 12 temporal parts are partly empty: the splits leave those out instead of writing first > last.
  SimulateOptions o;
  o.frames = 8;
  o.width = 16, o.height = 12;
  o.out = scratch("eight").string();
  simulate(o);
  Dataset d = read_dataset(o.out);
  for (const auto& [name, split] : d.splits)
    for (const auto* ranges : {&split.train, &split.val, &split.test, &split.train_semi_auto})
      for (const auto& r : *ranges) EXPECT_LE(r.first, r.last) << name;
  EXPECT_EQ(d.splits.at("D1-a").train.at(0).last, 7);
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

namespace {

geom::Mesh posed_mesh(const Individual& ind, const Surface& s) {
  geom::Mesh m;
  m.V.resize(static_cast<Eigen::Index>(s.vertices.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(ind.rig.skin.faces.size()), 3);
  for (size_t i = 0; i < s.vertices.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = s.vertices[i].transpose();
  for (size_t i = 0; i < ind.rig.skin.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) m.F(static_cast<Eigen::Index>(i), k) = ind.rig.skin.faces[i][k];
  return m;
}

// The rat and session `simulate` makes for this age (the same seeds, sim/seeds.hpp).
struct PresetRat {
  Individual ind;
  Sequence seq;
};
PresetRat preset_rat(std::uint64_t seed, int age, int markers, int frames) {
  PresetRat r{make_individual(age, markers, mix_seed(seed, kSeedIndividual + age)), {}};
  SequenceOptions so;
  so.frames = frames;
  so.seed = mix_seed(seed, kSeedBehaviour + age);
  r.seq = make_sequence(r.ind, so);
  return r;
}

// The `paper` preset over 12 frames (the fewest its 12-part splits allow) at a tiny resolution: every rat,
// truth_markers.csv for the 5 and 14 w rats.
constexpr int kPaperFrames = 12;
const fs::path& paper_dataset() {
  static fs::path dir = [] {
    fs::path d = scratch("paper3");
    SimulateOptions o;
    o.out = d.string();
    o.preset = "paper";
    o.frames = kPaperFrames;
    o.width = 64, o.height = 48;
    o.seed = 5;
    SimulateSummary sum = simulate(o);
    EXPECT_GT(sum.truth_marker_rows, 0);
    return d;
  }();
  return dir;
}

}  // namespace

TEST(SimDataset, TruthMarkersAreWrittenForTheRatsWithoutBeadsOnly) {
  // The small preset has no rat without beads: no file.
  EXPECT_FALSE(fs::exists(small_dataset() / kTruthMarkersFile));
  EXPECT_TRUE(read_truth_markers(small_dataset().string(), read_dataset(small_dataset().string())).empty());
  const fs::path& d = paper_dataset();
  Dataset ds = read_dataset(d.string());
  auto truth = read_truth_markers(d.string(), ds);
  ASSERT_FALSE(truth.empty());
  // The points are the beaded rats' markers by the model's names; they are on the 5 and 14 w rats, in every
  // frame, and seen like beads (most of them: trunk beads, 15 cameras).
  std::set<std::string> names;  // every marker of the beaded rats, as the model names its points
  for (int age : {7, 9, 11}) {
    Individual src = make_individual(age, paper_marker_count(age), mix_seed(5, kSeedIndividual + age));
    for (const auto& m : src.markers) names.insert(src.name + "/" + m.id);
  }
  EXPECT_EQ(names.size(), 58u + 33 + 66);
  for (const auto& m : ds.markers)
    EXPECT_TRUE(m.individual == "rat_7w" || m.individual == "rat_9w" || m.individual == "rat_11w") << m.individual;
  std::map<std::string, int> rows_of;
  std::set<std::string> sources;
  std::set<std::pair<std::string, int>> frames;
  for (const auto& t : truth) {
    ASSERT_TRUE(t.individual == "rat_5w" || t.individual == "rat_14w") << t.individual;
    EXPECT_EQ(t.session, t.individual == "rat_5w" ? "s05w" : "s14w");
    sources.insert(t.marker.substr(0, t.marker.find('/')));
    EXPECT_TRUE(names.count(t.marker)) << t.marker;
    ++rows_of[t.individual];
    frames.insert({t.individual, t.frame});
  }
  EXPECT_EQ(sources, (std::set<std::string>{"rat_7w", "rat_9w", "rat_11w"}));
  EXPECT_EQ(frames.size(), 2u * kPaperFrames);  // every frame of each
  for (const char* rat : {"rat_5w", "rat_14w"}) {
    EXPECT_GT(rows_of[rat], kPaperFrames * (58 + 33 + 66) / 2) << rat;  // most are seen by two cameras or more
    EXPECT_LT(rows_of[rat], kPaperFrames * (58 + 33 + 66)) << rat;      // some are hidden (ventral, under the body)
  }
  // Never drawn into the data: no marker rows, no beads for the 5 and 14 w rats.
  for (const auto& m : ds.markers) EXPECT_NE(m.session, "s05w");
}

TEST(SimDataset, TruthMarkersLieOnTheUnbeadedRatsPosedSkin) {
  // The rows of the 5 w rat against its posed surface (the same rat and session as simulate's): each within
  // the triangulation error of the skin (~1 mm in norm, a third of it along the normal on average).
  const fs::path& d = paper_dataset();
  auto truth = read_truth_markers(d.string(), read_dataset(d.string()));
  PresetRat r = preset_rat(5, 5, 0, kPaperFrames);
  double sum = 0, worst = 0;
  int n = 0;
  for (int f = 0; f < kPaperFrames; f += 3) {
    const auto& fr = r.seq.frames[f];
    geom::ClosestPointTree tree(posed_mesh(r.ind, pose_surface(r.ind, fr.pose, fr.t)));
    for (const auto& t : truth) {
      if (t.individual != "rat_5w" || t.frame != f) continue;
      double dist = tree.query(Eigen::Vector3d(t.x, t.y, t.z)).distance;
      sum += dist, worst = std::max(worst, dist), ++n;
    }
  }
  ASSERT_GT(n, 200);
  if (std::getenv("RATBODY_PRINT_TRUTH")) std::printf("5 w truth rows to the posed skin: mean %.3f mm, worst %.3f mm, %d rows\n", sum / n, worst, n);
  EXPECT_LT(sum / n, 0.8);  // the normal component of a 1 mm error: |N(0, 0.63)| averages 0.5 mm
  EXPECT_LT(worst, 4.0);
  // Far from any other rat's surface of the same frame: they are the 5 w rat's, not copied from the 7 w rat.
  PresetRat other = preset_rat(5, 7, 58, 1);
  geom::ClosestPointTree tree7(posed_mesh(other.ind, pose_surface(other.ind, other.seq.frames[0].pose, 0)));
  double far = 0;
  int m = 0;
  for (const auto& t : truth)
    if (t.individual == "rat_5w" && t.frame == 0) far += tree7.query(Eigen::Vector3d(t.x, t.y, t.z)).distance, ++m;
  if (std::getenv("RATBODY_PRINT_TRUTH")) std::printf("5 w truth rows to the 7 w rat's skin: mean %.3f mm\n", far / m);
  EXPECT_GT(far / m, 5.0);
}

TEST(SimDataset, ABeadedRatsOwnMarkersObservedAsTruthAreItsMarkersCsv) {
  // The same (face, barycentric) places observed as virtual points on the rat that carries them: seen in the
  // same frames as its beads of markers.csv (the same camera test), at the same places up to two draws of
  // the ~1 mm error.
  const fs::path& d = small_dataset();  // seed 7, 36 frames, 160x120
  Dataset ds = read_dataset(d.string());
  PresetRat r = preset_rat(7, 7, 58, 36);
  std::vector<Marker> points = r.ind.markers;
  for (auto& m : points) m.id = r.ind.name + "/" + m.id;
  auto cams = ratdome_cameras(160, 120);
  ObserveOptions oo;
  oo.virtual_points = &points;
  std::mt19937_64 obs(1), truth_rng(2);
  std::map<std::pair<int, std::string>, Eigen::Vector3d> csv;
  for (const auto& m : ds.markers)
    if (m.individual == "rat_7w" && m.label == "manual") csv[{m.frame, m.marker}] = Eigen::Vector3d(m.x, m.y, m.z);
  double sum = 0, worst = 0;
  int n = 0;
  for (int f = 0; f < 36; f += 4) {  // the manual frames
    const auto& fr = r.seq.frames[f];
    FrameObservation o = observe(r.ind, pose_surface(r.ind, fr.pose, fr.t), cams, oo, obs);
    auto measured = measure_virtual_points(o, oo.marker_noise_mm, truth_rng);
    ASSERT_EQ(measured.size(), r.ind.markers.size());
    for (size_t k = 0; k < points.size(); ++k) {
      EXPECT_EQ(o.virtual_cameras[k], o.marker_cameras[k]);
      EXPECT_EQ(o.virtual_truth[k], o.marker_truth[k]);
      auto it = csv.find({f, r.ind.markers[k].id});
      EXPECT_EQ(it != csv.end(), o.virtual_cameras[k] >= 2) << "frame " << f << " " << r.ind.markers[k].id;
      if (it == csv.end()) continue;
      double e = (measured[k] - it->second).norm();
      sum += e, worst = std::max(worst, e), ++n;
    }
  }
  ASSERT_GT(n, 200);
  if (std::getenv("RATBODY_PRINT_TRUTH")) std::printf("7 w own markers as truth vs markers.csv: mean %.3f mm, worst %.3f mm, %d rows\n", sum / n, worst, n);
  EXPECT_NEAR(sum / n, 1.41, 0.3);  // the difference of two errors of 1 mm mean norm: sqrt(2) mm
  EXPECT_LT(worst, 6.0);
}

TEST(SimDataset, VirtualPointsChangeNothingElseOfAnObservation) {
  PresetRat r = preset_rat(3, 7, 58, 1);
  Surface s = pose_surface(r.ind, r.seq.frames[0].pose, 0);
  std::vector<Marker> points = preset_rat(3, 11, 66, 1).ind.markers;
  auto cams = ratdome_cameras(80, 60);
  ObserveOptions plain, with;
  plain.colour = with.colour = true;
  plain.keypoint_noise_mm = with.keypoint_noise_mm = 1.0;
  with.virtual_points = &points;
  std::mt19937_64 a(4), b(4);
  FrameObservation x = observe(r.ind, s, cams, plain, a), y = observe(r.ind, s, cams, with, b);
  EXPECT_EQ(a(), b());  // the same draws
  EXPECT_EQ(x.marker_measured, y.marker_measured);
  EXPECT_EQ(x.marker_cameras, y.marker_cameras);
  EXPECT_EQ(x.keypoint_measured, y.keypoint_measured);
  for (size_t c = 0; c < cams.size(); ++c) {
    EXPECT_EQ(x.views[c].mask, y.views[c].mask);
    EXPECT_EQ(x.views[c].rgb, y.views[c].rgb);  // never drawn
  }
  EXPECT_TRUE(x.virtual_truth.empty());
  EXPECT_EQ(y.virtual_truth.size(), points.size());
}

TEST(SimDataset, TruthMarkersRoundTripAndAMalformedOneNamesFileLineAndField) {
  fs::path good = scratch("truth_good");
  Dataset h;
  h.keypoint_names = {"nose", "tail_base"};
  h.individuals = {{"r1", 7, "S1", 0}, {"r5", 5, "S5", 0}};
  h.keypoints = {{"S1", 0, "r1", "nose", 1, 2, 3}, {"S5", 0, "r5", "nose", 1, 2, 3}, {"S5", 1, "r5", "nose", 1, 2, 3}};
  h.markers = {{"S1", 0, "r1", "m1", 0, 1, 2, "manual"}};
  write_dataset(good.string(), h);
  std::vector<TruthMarkerRow> rows = {{"S5", 0, "r5", "r1/m1", 1.5, -2.25, 3.125}, {"S5", 0, "r5", "r1/m2", 0, 0, -0.0004},
                                      {"S5", 1, "r5", "r1/m1", 100, 200, 300}};
  write_truth_markers(good.string(), rows);
  EXPECT_EQ(read_file(good / kTruthMarkersFile),
            "session,frame,individual,marker,x,y,z\nS5,0,r5,r1/m1,1.500,-2.250,3.125\nS5,0,r5,r1/m2,0.000,0.000,0.000\n"
            "S5,1,r5,r1/m1,100.000,200.000,300.000\n");
  auto back = read_truth_markers(good.string(), read_dataset(good.string()));
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].marker, "r1/m1");
  EXPECT_EQ(back[2].frame, 1);
  EXPECT_DOUBLE_EQ(back[0].y, -2.25);
  EXPECT_DOUBLE_EQ(back[2].z, 300);
  write_truth_markers(good.string(), back);
  auto again = read_truth_markers(good.string(), read_dataset(good.string()));
  EXPECT_EQ(again.size(), back.size());
  int n = 0;
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& needle) {
    fs::path bad = scratch("truth_bad" + std::to_string(n++));
    fs::copy(good, bad, fs::copy_options::recursive);
    std::string s = read_file(bad / kTruthMarkersFile);
    size_t at = s.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    spit(bad / kTruthMarkersFile, s);
    Dataset ds = read_dataset(bad.string());
    try {
      read_truth_markers(bad.string(), ds);
      ADD_FAILURE() << "no error: " << needle;
    } catch (const InputError& e) {
      std::string what = e.what();
      EXPECT_NE(what.find((bad / kTruthMarkersFile).string() + ":"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expect_error("session,frame", "sesion,frame", "truth_markers.csv:1: header");
  expect_error("S5,0,r5,r1/m2,0.000", "S5,0,r5,r1/m2,zero", "truth_markers.csv:3: x: 'zero' is not a number");
  expect_error("S5,0,r5,r1/m2,0.000,0.000,0.000", "S5,0,r5,r1/m2,0.000,0.000", "truth_markers.csv:3: 6 fields");
  expect_error("S5,1,r5", "S5,-1,r5", "truth_markers.csv:4: frame");
  expect_error("S5,1,r5", "S9,1,r5", "truth_markers.csv:4: session: 'S9'");
  expect_error("S5,1,r5", "S5,1,r6", "truth_markers.csv:4: individual: 'r6'");
  expect_error("r1/m2", "m2", "truth_markers.csv:3: marker: 'm2' is not <individual>/<marker id>");
  expect_error("r1/m2", "r1/", "truth_markers.csv:3: marker: 'r1/'");
  expect_error("r1/m2", "r7/m2", "truth_markers.csv:3: marker: individual 'r7'");
  expect_error("r1/m2", "r1/m1", "truth_markers.csv:3: marker: 'r1/m1' appears twice in this frame");
  expect_error("S5,1,r5,r1/m1", "S5,1,,r1/m1", "truth_markers.csv:4: individual is empty");
  expect_error("300.000\n", "300.000\n\n", "truth_markers.csv:5: empty line");
}
