// Surface writers: CSV and HDF5 round-trip bit for bit through their readers, PLY point clouds and meshes
// read back with the project's PLY reader, every file whole or not at all (no temporary left behind, an
// existing file untouched when a write fails), and bad files of our own formats give clear errors.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <thread>

#include "ratbody/error.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/surface.hpp"
#include "ratbody/atomic_file.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::io;
using ratbody::test::error_of;
using ratbody::test::temp_path;
using ratbody::test::write_text;
namespace fs = std::filesystem;

namespace {

// Random floats over many magnitudes (including subnormal-free tiny, large and negative values), so the
// round trip tests the number formatting, not just easy values.
SurfaceTrack sample(size_t F, size_t N, bool with_invalid, uint32_t seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::uniform_int_distribution<int> e(-20, 12);
  SurfaceTrack s;
  for (size_t j = 0; j < N; ++j) s.point_names.push_back((j % 2 ? "d" : "l") + std::to_string(j));
  for (size_t f = 0; f < F; ++f) s.frames.push_back(static_cast<int>(3 * f + 5));
  for (size_t i = 0; i < F * N * 3; ++i) s.xyz.push_back(std::ldexp(u(rng), e(rng)));
  s.xyz[0] = 0.1f;
  s.xyz[1] = -0.0f;
  s.xyz[2] = 123456.789f;
  if (with_invalid) {
    s.valid.assign(F * N, 1);
    for (size_t i = 3; i < F * N; i += 5) {
      s.valid[i] = 0;
      for (int c = 0; c < 3; ++c) s.xyz[i * 3 + c] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  return s;
}

void expect_bit_equal(const SurfaceTrack& a, const SurfaceTrack& b) {
  EXPECT_EQ(a.point_names, b.point_names);
  EXPECT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.xyz.size(), b.xyz.size());
  ASSERT_EQ(a.valid.empty(), b.valid.empty());
  if (!a.valid.empty()) EXPECT_EQ(a.valid, b.valid);
  for (size_t i = 0; i < a.xyz.size(); ++i) {
    if (!a.is_valid(i / 3 / a.num_points(), (i / 3) % a.num_points())) continue;
    EXPECT_EQ(std::memcmp(&a.xyz[i], &b.xyz[i], sizeof(float)), 0) << i << ": " << a.xyz[i] << " vs " << b.xyz[i];
  }
}

bool has_temporary(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  return false;
}

std::string fresh_dir(const std::string& name) {
  const std::string d = temp_path(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

// An ensemble's spread (spread_mm) round-trips bit for bit through CSV (a sixth column) and HDF5 (a dataset); a
// negative or non-finite spread of a valid point is refused, naming the point.
TEST(IoSurface, spread_round_trips_through_csv_and_hdf5) {
  SurfaceTrack s = sample(4, 6, true);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.f, 5.f);
  for (size_t i = 0; i < 4 * 6; ++i) s.spread_mm.push_back(s.valid[i] ? u(rng) : std::numeric_limits<float>::quiet_NaN());
  const std::string dir = temp_path("surface_spread");
  fs::create_directories(dir);
  write_surface_csv(dir + "/s.csv", s);
  EXPECT_EQ(test::read_file(dir + "/s.csv").substr(0, 28), "frame,point,x,y,z,spread_mm\n");
  write_surface_h5(dir + "/s.h5", s);
  for (const SurfaceTrack& back : {read_surface_csv(dir + "/s.csv", s.point_names), read_surface_h5(dir + "/s.h5")}) {
    expect_bit_equal(s, back);
    ASSERT_EQ(back.spread_mm.size(), s.spread_mm.size());
    for (size_t i = 0; i < s.spread_mm.size(); ++i)
      if (s.valid[i]) EXPECT_EQ(std::memcmp(&s.spread_mm[i], &back.spread_mm[i], sizeof(float)), 0) << i;
  }
  EXPECT_TRUE(read_surface_h5(dir + "/s.h5").spread_mm.size() == 24 && sample(2, 2, false).spread_mm.empty());
  s.spread_mm[1] = -1;
  EXPECT_NE(error_of([&] { write_surface_csv(dir + "/bad.csv", s); }).find("the spread of point d1 of frame 5 is not a finite number >= 0"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/bad.csv"));
}

TEST(IoSurface, CsvRoundTripsBitExactly) {
  const std::string dir = fresh_dir("csv");
  for (bool invalid : {false, true}) {
    const SurfaceTrack s = sample(7, 13, invalid);
    const std::string p = dir + "/surface.csv";
    write_surface_csv(p, s);
    EXPECT_EQ(test::read_file(p).substr(0, 18), "frame,point,x,y,z\n");
    expect_bit_equal(s, read_surface_csv(p, s.point_names));
    EXPECT_FALSE(has_temporary(dir));
  }
  // Without the names: first appearance order (all present here).
  const SurfaceTrack s = sample(3, 4, false);
  write_surface_csv(dir + "/s.csv", s);
  expect_bit_equal(s, read_surface_csv(dir + "/s.csv"));
}

TEST(IoSurface, H5RoundTripsBitExactly) {
  const std::string dir = fresh_dir("h5");
  for (bool invalid : {false, true}) {
    const SurfaceTrack s = sample(9, 17, invalid);
    const std::string p = dir + "/surface.h5";
    write_surface_h5(p, s);
    expect_bit_equal(s, read_surface_h5(p));
    EXPECT_FALSE(has_temporary(dir));
  }
}

// What the surface is travels as the root group's string attributes, and the same track makes the same bytes
// (no modification times in the file), so a resumed `ratbody predict` can be compared with an uninterrupted one.
TEST(IoSurface, H5AttributesRoundTripAndTheSameTrackMakesTheSameBytes) {
  const std::string dir = fresh_dir("h5_attributes");
  SurfaceTrack s = sample(4, 5, true);
  s.attributes = {{"model_file", "/models/a.safetensors"}, {"ratbody_commit", ""}, {"up_axis_change", "-y rotated onto +z"}};
  write_surface_h5(dir + "/a.h5", s);
  EXPECT_EQ(read_surface_h5(dir + "/a.h5").attributes, s.attributes);
  SurfaceTrack none = s;
  none.attributes.clear();
  write_surface_h5(dir + "/none.h5", none);
  EXPECT_TRUE(read_surface_h5(dir + "/none.h5").attributes.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // HDF5's times have whole seconds
  write_surface_h5(dir + "/b.h5", s);
  const std::string a = test::read_file(dir + "/a.h5");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == test::read_file(dir + "/b.h5"));
  s.attributes[""] = "x";
  EXPECT_NE(error_of([&] { write_surface_h5(dir + "/c.h5", s); }).find("an attribute has an empty name"), std::string::npos);
}

// What each point is travels as string-array attributes of point_names (one value per point), read back as written;
// a wrong count is refused naming the attribute.
TEST(IoSurface, H5PointAttributesRoundTrip) {
  const std::string dir = fresh_dir("h5_point_attributes");
  SurfaceTrack s = sample(3, 4, false);
  s.point_attributes = {{"location", {"dorsal, near tail_base (12 mm)", "ventral, near nose (30 mm)", "left lateral, near ear_left (5 mm)",
                                      "right lateral, near paw_back_right (0 mm)"}},
                        {"side", {"dorsal", "ventral", "left lateral", "right lateral"}}};
  write_surface_h5(dir + "/a.h5", s);
  const SurfaceTrack back = read_surface_h5(dir + "/a.h5");
  EXPECT_EQ(back.point_attributes, s.point_attributes);
  EXPECT_EQ(back.point_names, s.point_names);
  s.point_attributes["side"].pop_back();
  EXPECT_NE(error_of([&] { write_surface_h5(dir + "/b.h5", s); }).find("point attribute side holds 3 values, expected one per point (4)"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/b.h5"));
}

TEST(IoSurface, PlyPointsAndMeshes) {
  const std::string dir = fresh_dir("ply");
  SurfaceTrack s = sample(3, 5, false);
  for (float& v : s.xyz) v = std::round(v * 100.f) / 7.f;
  const std::vector<int> faces = {0, 1, 2, 0, 2, 3, 0, 3, 4};
  const auto meshes = write_surface_ply_meshes(dir, "mesh", s, faces);
  ASSERT_EQ(meshes.size(), 3u);
  EXPECT_EQ(meshes[1], surface_ply_path(dir, "mesh", 8));
  EXPECT_EQ(fs::path(meshes[1]).filename(), "mesh_000008.ply");
  for (size_t f = 0; f < 3; ++f) {
    const geom::Mesh m = geom::read_ply(meshes[f]);
    ASSERT_EQ(m.num_vertices(), 5);
    ASSERT_EQ(m.num_faces(), 3);
    for (int j = 0; j < 5; ++j)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(static_cast<float>(m.V(j, c)), s.xyz[(f * 5 + j) * 3 + c]);
    EXPECT_EQ(m.F(2, 2), 4);
  }
  // An invalid point drops its faces from the mesh and itself from the point cloud.
  s.valid.assign(15, 1);
  s.valid[1 * 5 + 4] = 0;
  const auto m2 = write_surface_ply_meshes(dir, "mesh_invalid", s, faces);
  EXPECT_EQ(geom::read_ply(m2[0]).num_faces(), 3);
  EXPECT_EQ(geom::read_ply(m2[1]).num_faces(), 2);
  const auto pts = write_surface_ply_points(dir, "points", s);
  const geom::Mesh c1 = geom::read_ply(pts[1]);
  ASSERT_EQ(c1.num_vertices(), 4);
  EXPECT_EQ(c1.num_faces(), 0);
  EXPECT_EQ(static_cast<float>(c1.V(3, 2)), s.xyz[(1 * 5 + 3) * 3 + 2]);
  EXPECT_FALSE(has_temporary(dir));
  // Bad faces and non-finite mesh points are refused before any file is written.
  const std::string bad = fresh_dir("ply_bad");
  EXPECT_NE(error_of([&] { write_surface_ply_meshes(bad, "m", s, {0, 1, 5}); }).find("face 0 has point index 5 out of range [0, 5)"),
            std::string::npos);
  s.xyz[7] = std::numeric_limits<float>::quiet_NaN();
  s.valid[2] = 0;
  EXPECT_NE(error_of([&] { write_surface_ply_meshes(bad, "m", s, faces); }).find("is not finite: a mesh keeps every vertex"),
            std::string::npos);
  EXPECT_TRUE(fs::is_empty(bad));
}

// A write that fails leaves the file that was there, and no temporary: the target is a directory (rename
// fails) or the temporary's name is taken by a directory (open fails).
TEST(IoSurface, FailedWritesLeaveExistingFilesAndNoTemporary) {
  const SurfaceTrack s = sample(2, 3, false);
  const std::string dir = fresh_dir("atomic");
  const std::string existing = dir + "/keep.csv";
  write_text("atomic/keep.csv", "old contents\n");
  fs::create_directories(ratbody::temporary_path(existing));  // the temporary cannot be made
  std::string msg = error_of([&] { write_surface_csv(existing, s); });
  EXPECT_NE(msg.find("keep.csv: cannot open"), std::string::npos) << msg;
  EXPECT_EQ(test::read_file(existing), "old contents\n");
  fs::remove(ratbody::temporary_path(existing));

  const std::string h5 = dir + "/keep.h5";
  write_text("atomic/keep.h5", "old h5\n");
  fs::create_directories(ratbody::temporary_path(h5));
  msg = error_of([&] { write_surface_h5(h5, s); });
  EXPECT_NE(msg.find("keep.h5: cannot create"), std::string::npos) << msg;
  EXPECT_EQ(test::read_file(h5), "old h5\n");
  fs::remove(ratbody::temporary_path(h5));

  const std::string target_dir = dir + "/a_directory.h5";
  fs::create_directories(target_dir + "/inside");
  msg = error_of([&] { write_surface_h5(target_dir, s); });
  EXPECT_NE(msg.find("cannot rename"), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_directory(target_dir + "/inside"));
  EXPECT_FALSE(has_temporary(dir));

  // Inconsistent input: nothing written.
  SurfaceTrack bad = s;
  bad.xyz.pop_back();
  msg = error_of([&] { write_surface_csv(dir + "/bad.csv", bad); });
  EXPECT_NE(msg.find("bad.csv: xyz holds 17 values, expected frames × points × 3 = 18"), std::string::npos) << msg;
  bad = s;
  bad.point_names[1] = "a,b";
  EXPECT_NE(error_of([&] { write_surface_h5(dir + "/bad.h5", bad); }).find("holds a comma"), std::string::npos);
  bad = s;
  bad.frames[1] = bad.frames[0];
  EXPECT_NE(error_of([&] { write_surface_csv(dir + "/bad.csv", bad); }).find("appears twice"), std::string::npos);
  bad = s;
  bad.xyz[4] = std::numeric_limits<float>::infinity();
  EXPECT_NE(error_of([&] { write_surface_csv(dir + "/bad.csv", bad); }).find("is valid but not finite"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/bad.csv"));
  EXPECT_FALSE(fs::exists(dir + "/bad.h5"));
  EXPECT_FALSE(has_temporary(dir));
}

TEST(IoSurface, BadOwnFilesAreClearErrors) {
  const SurfaceTrack s = sample(4, 6, false);
  const std::string dir = fresh_dir("bad_own");
  const std::string csv = dir + "/s.csv";
  write_surface_csv(csv, s);
  const std::string text = test::read_file(csv);
  write_text("bad_own/cut.csv", text.substr(0, text.size() - 5));
  std::string msg = error_of([&] { read_surface_csv(dir + "/cut.csv"); });
  EXPECT_NE(msg.find("cut.csv:line 25: the file ends inside this line"), std::string::npos) << msg;
  write_text("bad_own/cut2.csv", text.substr(0, text.rfind(',')) + "\n");
  msg = error_of([&] { read_surface_csv(dir + "/cut2.csv"); });
  EXPECT_NE(msg.find("cut2.csv:line 25: has"), std::string::npos) << msg;
  std::string g = text;
  g.replace(g.find("\n8,") + 1, 1, "q");
  write_text("bad_own/garbled.csv", g);
  msg = error_of([&] { read_surface_csv(dir + "/garbled.csv"); });
  EXPECT_NE(msg.find("garbled.csv:line 8, column 1 (frame): expected an integer frame"), std::string::npos) << msg;
  write_text("bad_own/twice.csv", text + text.substr(text.find('\n') + 1, text.find('\n', 18) - text.find('\n')));
  msg = error_of([&] { read_surface_csv(dir + "/twice.csv"); });
  EXPECT_NE(msg.find("twice.csv:line 26: point 'l0' appears twice in frame 5"), std::string::npos) << msg;
  msg = error_of([&] { read_surface_csv(csv, {"l0", "d1"}); });
  EXPECT_NE(msg.find("line 4, column 2 (point): point 'l2' is not one of the expected names"), std::string::npos) << msg;

  const std::string h5 = dir + "/s.h5";
  write_surface_h5(h5, s);
  const std::string bytes = test::read_file(h5);
  write_text("bad_own/cut.h5", bytes.substr(0, bytes.size() / 2));
  msg = error_of([&] { read_surface_h5(dir + "/cut.h5"); });
  EXPECT_NE(msg.find("cut.h5: cannot open as HDF5 (truncated or damaged file)"), std::string::npos) << msg;
  std::string gb = bytes;
  for (size_t i = 0; i < 8; ++i) gb[i] = 'x';
  write_text("bad_own/garbled.h5", gb);
  msg = error_of([&] { read_surface_h5(dir + "/garbled.h5"); });
  EXPECT_NE(msg.find("garbled.h5: not an HDF5 file"), std::string::npos) << msg;
  write_text("bad_own/text.h5", "frame,point,x,y,z\n");
  EXPECT_NE(error_of([&] { read_surface_h5(dir + "/text.h5"); }).find("not an HDF5 file"), std::string::npos);
}
