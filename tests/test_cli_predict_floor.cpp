// `ratbody predict --meshes` on the shipped DANNCE fixture with the shipped model: the floor (--floor) bounds the
// dense surface, and the map's surface landmarks (DANNCE's Tail(mid), Tail(end)) pull its tail; surface.json says so.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/keypoints.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;

const std::string kDannce = std::string(RATBODY_SHARED_DIR) + "/fixtures/dannce/save_data_AVG.mat";
const std::string kMaps = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/";

// The fixture's first frames, by its own numbering.
constexpr const char* kFrames = "--frames 1:61";  // frames 1, 11, ..., 51

struct Meshes {
  std::vector<int> frames;
  std::vector<geom::Mesh> meshes;
};

Meshes read_meshes(const std::string& out) {
  Meshes m;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(out + "/meshes")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    const std::string stem = p.stem().string();
    m.frames.push_back(std::stoi(stem.substr(stem.rfind('_') + 1)));
    m.meshes.push_back(geom::read_mesh(p.string()));
  }
  return m;
}

// Per frame: the lowest observed paw (mm), and the file's points by name.
struct FilePoints {
  std::map<int, double> lowest_paw;
  std::map<int, std::map<std::string, Eigen::Vector3d>> points;
};

FilePoints file_points() {
  const io::KeypointMap map = io::read_keypoint_map(kMaps + "dannce_mouse22.json");
  const io::KeypointTrack src = io::read_source_points(kDannce, io::KeypointFormat::dannce, &map);
  FilePoints fp;
  for (size_t f = 0; f < src.num_frames(); ++f)
    for (size_t k = 0; k < src.num_keypoints(); ++k) {
      if (!src.is_observed(f, k)) continue;
      const float* x = src.point(f, k);
      const std::string& name = src.keypoint_names[k];
      fp.points[src.frames[f]][name] = Eigen::Vector3d(x[0], x[1], x[2]);
      if (name.find("paw") != std::string::npos) {
        auto it = fp.lowest_paw.find(src.frames[f]);
        if (it == fp.lowest_paw.end() || x[2] < it->second) fp.lowest_paw[src.frames[f]] = x[2];
      }
    }
  return fp;
}

double nearest(const geom::Mesh& m, const Eigen::Vector3d& x) {
  return (m.V.rowwise() - x.transpose()).rowwise().norm().minCoeff();
}

TEST(CliPredictFloor, the_floor_and_the_tail_points_bound_the_fixtures_meshes) {
  const FilePoints fp = file_points();
  const std::string bounded = test::temp_path("floor_bounded"), free = test::temp_path("floor_free");
  // The map without its surface landmarks, for the unbounded run.
  const std::string plain_map = test::temp_path("floor_plain_map.json");
  {
    std::ifstream in(kMaps + "dannce_mouse22.json");
    json j = json::parse(in);
    j.erase("surface_landmarks");
    std::ofstream(plain_map) << j.dump(2);
  }
  auto r = run_cli("predict --keypoints " + kDannce + " --map " + kMaps + "dannce_mouse22.json " + kFrames + " --meshes --backend ref --out " + bounded);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("predict: the floor (the lowest observed paw of each frame): "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pulled onto the map's surface landmarks (tail:0.3 = Tail(mid), tail:0.6 = Tail(end))"), std::string::npos) << r.out;
  r = run_cli("predict --keypoints " + kDannce + " --map " + plain_map + " " + kFrames + " --meshes --floor none --backend ref --out " + free);
  ASSERT_EQ(r.code, 0) << r.out;

  std::ifstream in(bounded + "/surface.json");
  const json j = json::parse(in);
  EXPECT_EQ(j["meshes"]["floor"]["bound"], "the lowest observed paw of each frame");
  EXPECT_EQ(j["meshes"]["floor"]["margin_mm"], 2.0);
  EXPECT_EQ(j["meshes"]["surface_landmarks"], "tail:0.3 = Tail(mid), tail:0.6 = Tail(end)");
  EXPECT_EQ(j["request"]["floor"], "paws");

  const Meshes b = read_meshes(bounded), f = read_meshes(free);
  ASSERT_EQ(b.frames, f.frames);
  ASSERT_EQ(b.frames.size(), 6u);
  double below_b = 0, below_f = 0, end_b = 0, end_f = 0;
  for (size_t i = 0; i < b.frames.size(); ++i) {
    const int frame = b.frames[i];
    const double floor = fp.lowest_paw.at(frame);
    const auto count_below = [&](const geom::Mesh& m) { return double((m.V.col(2).array() < floor - 5.0).count()) / double(m.V.rows()); };
    below_b += count_below(b.meshes[i]) / 6, below_f += count_below(f.meshes[i]) / 6;
    EXPECT_GT(b.meshes[i].V.col(2).minCoeff(), floor - 2.0 - 3.0) << "frame " << frame << ": held near the floor";
    const Eigen::Vector3d tail_end = fp.points.at(frame).at("Tail(end)");
    end_b += nearest(b.meshes[i], tail_end) / 6, end_f += nearest(f.meshes[i], tail_end) / 6;
  }
  std::printf("DANNCE fixture, frames 1-51: vertices > 5 mm below the lowest paw %.1f %% -> %.1f %%; nearest vertex to Tail(end) %.1f -> %.1f mm\n",
              100 * below_f, 100 * below_b, end_f, end_b);
  EXPECT_GT(below_f, 0.05) << "the unbounded surfaces go through the floor (else this test shows nothing)";
  EXPECT_EQ(below_b, 0.0);
  EXPECT_LT(end_b, 5.0);
  EXPECT_GT(end_f, 15.0);
}

TEST(CliPredictFloor, a_bad_floor_is_refused_before_any_work) {
  const std::string out = test::temp_path("floor_bad");
  for (const char* bad : {"floor", "1e999", "12mm", "paw"}) {
    const auto r = run_cli("predict --keypoints " + kDannce + " --map " + kMaps + "dannce_mouse22.json --meshes --floor '" + bad + "' --out " + out);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("--floor must be paws, none or a height in mm"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  // A stated floor is the floor of every frame.
  const auto r = run_cli("predict --keypoints " + kDannce + " --map " + kMaps + "dannce_mouse22.json " + kFrames +
                         " --meshes --floor 10 --backend ref --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("predict: the floor (stated, z = 10 mm)"), std::string::npos) << r.out;
  for (const auto& m : read_meshes(out).meshes) EXPECT_GT(m.V.col(2).minCoeff(), 10.0 - 2.0 - 3.0);
}

}  // namespace
}  // namespace ratbody
