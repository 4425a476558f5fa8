// io::SurfaceStreamWriter (what `ratbody predict` writes surface.csv and surface.h5 with, a chunk at a time):
// the CSV has write_surface_csv's bytes for the same track and the HDF5 file reads back as write_surface_h5's
// does (points, frames, valid where a frame was not predicted, spread_mm, attributes), whatever the chunks; the
// same chunks make the same bytes; a writer destroyed before finish() leaves no file and no temporary.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/io/surface.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::io;
namespace fs = std::filesystem;

namespace {

constexpr size_t kFrames = 7, kPoints = 4;
const std::vector<uint8_t> kPredicted = {1, 1, 0, 1, 1, 0, 1};

// A session as predict_sequence hands it over: NaN points (and spread) where a frame was not predicted.
SurfaceTrack session(bool spread) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-200.f, 200.f);
  SurfaceTrack s;
  for (size_t j = 0; j < kPoints; ++j) s.point_names.push_back("rat/d" + std::to_string(j));
  for (size_t f = 0; f < kFrames; ++f) s.frames.push_back(static_cast<int>(10 * f + 1));
  s.valid.assign(kFrames * kPoints, 0);
  for (size_t f = 0; f < kFrames; ++f)
    for (size_t j = 0; j < kPoints; ++j) {
      s.valid[f * kPoints + j] = kPredicted[f];
      for (int c = 0; c < 3; ++c) s.xyz.push_back(kPredicted[f] ? u(rng) : std::numeric_limits<float>::quiet_NaN());
      if (spread) s.spread_mm.push_back(kPredicted[f] ? std::abs(u(rng)) / 50 : std::numeric_limits<float>::quiet_NaN());
    }
  s.attributes = {{"model_file", "shipped:ratbody-sim-rat10"}, {"frames_predicted", "5"}};
  return s;
}

// `s` through the stream writer in chunks of `chunk` frames.
void stream(const SurfaceTrack& s, const std::string& csv, const std::string& h5, size_t chunk) {
  SurfaceStreamWriter w(csv, h5, s.point_names, s.frames, !s.spread_mm.empty());
  for (size_t first = 0; first < kFrames; first += chunk) {
    const size_t n = std::min(chunk, kFrames - first);
    const auto from = [&](const std::vector<float>& v, size_t per) {
      return v.empty() ? std::vector<float>{} : std::vector<float>(v.begin() + first * per, v.begin() + (first + n) * per);
    };
    w.add(first, n, from(s.xyz, kPoints * 3), from(s.spread_mm, kPoints),
          std::vector<uint8_t>(kPredicted.begin() + first, kPredicted.begin() + first + n));
  }
  w.finish(s.attributes);
}

bool same_floats(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST(IoSurfaceStream, ChunksWriteTheWholeTracksFiles) {
  for (const bool spread : {false, true}) {
    const fs::path dir = test::temp_path(spread ? "surface_stream_spread" : "surface_stream");
    fs::remove_all(dir);
    fs::create_directories(dir);
    const SurfaceTrack s = session(spread);
    write_surface_csv((dir / "whole.csv").string(), s);
    write_surface_h5((dir / "whole.h5").string(), s);
    for (const size_t chunk : {1, 3, 7}) {
      const std::string csv = (dir / ("c" + std::to_string(chunk) + ".csv")).string(), h5 = (dir / ("c" + std::to_string(chunk) + ".h5")).string();
      stream(s, csv, h5, chunk);
      EXPECT_EQ(test::read_file(csv), test::read_file((dir / "whole.csv").string())) << "chunk " << chunk;
      const SurfaceTrack whole = read_surface_h5((dir / "whole.h5").string()), got = read_surface_h5(h5);
      EXPECT_EQ(got.point_names, whole.point_names);
      EXPECT_EQ(got.frames, whole.frames);
      EXPECT_EQ(got.valid, whole.valid);
      EXPECT_EQ(got.valid, s.valid);
      EXPECT_TRUE(same_floats(got.xyz, whole.xyz)) << "chunk " << chunk;  // NaN where not predicted, bit for bit
      EXPECT_TRUE(same_floats(got.spread_mm, whole.spread_mm)) << "chunk " << chunk;
      EXPECT_EQ(got.attributes, s.attributes);
    }
    // The same chunks, the same bytes; other chunks, the same bytes too.
    stream(s, (dir / "again.csv").string(), (dir / "again.h5").string(), 3);
    EXPECT_TRUE(test::read_file((dir / "again.h5").string()) == test::read_file((dir / "c3.h5").string()));
    EXPECT_TRUE(test::read_file((dir / "c1.h5").string()) == test::read_file((dir / "c3.h5").string()));
    for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(IoSurfaceStream, EveryFramePredictedWritesNoValidDataset) {
  const fs::path dir = test::temp_path("surface_stream_all");
  fs::remove_all(dir);
  fs::create_directories(dir);
  SurfaceTrack s = session(false);
  SurfaceStreamWriter w((dir / "s.csv").string(), (dir / "s.h5").string(), s.point_names, {1, 2}, false);
  std::vector<float> xyz(2 * kPoints * 3, 1.5f);
  w.add(0, 2, xyz, {}, {1, 1});
  w.finish({});
  EXPECT_TRUE(read_surface_h5((dir / "s.h5").string()).valid.empty());
  EXPECT_EQ(read_surface_csv((dir / "s.csv").string()).num_frames(), 2u);
}

TEST(IoSurfaceStream, UnfinishedLeavesNothingAndBadChunksAreRefused) {
  const fs::path dir = test::temp_path("surface_stream_unfinished");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const SurfaceTrack s = session(false);
  const std::string csv = (dir / "s.csv").string(), h5 = (dir / "s.h5").string();
  {
    SurfaceStreamWriter w(csv, h5, s.point_names, s.frames, false);
    w.add(0, 1, std::vector<float>(s.xyz.begin(), s.xyz.begin() + kPoints * 3), {}, {1});
    EXPECT_NE(test::error_of([&] { w.add(3, 1, std::vector<float>(kPoints * 3, 1.f), {}, {1}); }).find("out of order"), std::string::npos);
    EXPECT_NE(test::error_of([&] { w.finish({}); }).find("finished after 1 of 7 frames"), std::string::npos);
    std::vector<float> bad(kPoints * 3, 1.f);
    bad[4] = std::numeric_limits<float>::infinity();
    EXPECT_NE(test::error_of([&] { w.add(1, 1, bad, {}, {1}); }).find("frame 11: point rat/d1 is not finite"), std::string::npos);
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "the temporaries stay after an unfinished writer";
}
