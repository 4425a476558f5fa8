// Numbers that go bad (issue 22 item 5), as the readers meet them: NaN and infinite coordinates, coordinates past
// float's range or kilometres away, frames with every keypoint missing or every keypoint at one place, and a rat
// ten times larger or smaller than a rat. Each has one stated behaviour (docs/reliability.md): the point is
// missing (observed = 0), the frame is kept with its other points, or the file is refused naming why.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>

#include "ratbody/data/dataset.hpp"
#include "ratbody/io/keypoints.hpp"
#include "support/files.hpp"

namespace ratbody {
namespace {
using io::KeypointFormat;
using io::KeypointTrack;

// A standing rat in mm, the model's keypoints (nose, eyes, ears, paws, tail base), +z up, walking along x.
constexpr float kRat[10][3] = {{100, 0, 40}, {85, 10, 50}, {85, -10, 50}, {70, 15, 55}, {70, -15, 55},
                               {60, 20, 2},  {55, -20, 0}, {-30, 25, 1},  {-35, -25, 3}, {-70, 0, 30}};

std::string number(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

// An Anipose pose-3d CSV of `frames` frames; cell(f, k, c) may replace a coordinate's text ("" keeps it).
std::string anipose(size_t frames, const std::function<std::string(size_t, size_t, int)>& cell = {}, double scale = 1) {
  std::ostringstream os;
  for (const char* k : io::kModelKeypoints) os << k << "_x," << k << "_y," << k << "_z,";
  os << "fnum\n";
  for (size_t f = 0; f < frames; ++f) {
    for (size_t k = 0; k < 10; ++k)
      for (int c = 0; c < 3; ++c) {
        std::string s = cell ? cell(f, k, c) : "";
        if (s.empty()) s = number(scale * (kRat[k][c] + (c == 0 ? 5.0 * double(f) : 0.0)));
        os << (s == "<empty>" ? "" : s) << ",";
      }
    os << f << "\n";
  }
  return os.str();
}

size_t observed_in_frame(const KeypointTrack& t, size_t f) {
  size_t n = 0;
  for (size_t k = 0; k < t.num_keypoints(); ++k) n += t.is_observed(f, k);
  return n;
}

// Every observed point of a track is finite: what the model is given never holds NaN or inf.
void expect_observed_points_finite(const KeypointTrack& t) {
  for (size_t f = 0; f < t.num_frames(); ++f)
    for (size_t k = 0; k < t.num_keypoints(); ++k)
      if (t.is_observed(f, k))
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isfinite(t.point(f, k)[c])) << "frame " << f << " keypoint " << k;
}

// NaN, inf (in any spelling strtod takes), a finite double past float's range and a point 100 km away: each is
// that one point missing, in every frame where it stands; the frame keeps its other nine points.
TEST(ReliabilityNumbers, nan_inf_and_far_coordinates_are_missing_points_not_errors) {
  const std::array<std::string, 7> bad = {"nan", "inf", "-inf", "Infinity", "1e39", "-1e39", "1e8"};
  const std::string path = test::write_text("bad_numbers.csv", anipose(12, [&](size_t f, size_t k, int c) {
    return f < bad.size() && k == f % 10 && c == int(f % 3) ? bad[f] : std::string();
  }));
  const KeypointTrack t = io::read_keypoints(path, KeypointFormat::anipose);
  ASSERT_EQ(t.num_frames(), 12u);
  for (size_t f = 0; f < bad.size(); ++f) {
    EXPECT_FALSE(t.is_observed(f, f % 10)) << "frame " << f << ": '" << bad[f] << "' kept as a point";
    EXPECT_TRUE(std::isnan(t.point(f, f % 10)[0])) << "frame " << f;
    EXPECT_EQ(observed_in_frame(t, f), 9u) << "frame " << f << " (" << bad[f] << ") lost more than the one point";
  }
  for (size_t f = bad.size(); f < 12; ++f) EXPECT_EQ(observed_in_frame(t, f), 10u);
  expect_observed_points_finite(t);
  // Stated units change nothing: the same points are missing after a conversion from cm.
  io::KeypointReadOptions cm;
  cm.units = io::Units::cm;
  const KeypointTrack t_cm = io::read_keypoints(path, KeypointFormat::anipose, std::nullopt, cm);
  EXPECT_EQ(t_cm.observed, t.observed);
  expect_observed_points_finite(t_cm);
}

// A text that is no number is still an error naming the line and the column.
TEST(ReliabilityNumbers, a_field_that_is_no_number_is_an_error_naming_line_and_column) {
  const std::string path = test::write_text("not_a_number.csv", anipose(12, [](size_t f, size_t k, int c) {
    return f == 4 && k == 2 && c == 1 ? std::string("12..5") : std::string();
  }));
  const std::string msg = test::error_of([&] { io::read_keypoints(path, KeypointFormat::anipose); });
  EXPECT_NE(msg.find("not_a_number.csv:line 6, column 8 (eye_right_y)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'12..5'"), std::string::npos) << msg;
}

// A frame with every keypoint missing (an empty row of fields) is a frame with nothing observed; the track keeps
// it (predict counts it among the frames "without enough keypoints").
TEST(ReliabilityNumbers, a_frame_with_every_keypoint_missing_is_kept_with_nothing_observed) {
  const std::string path = test::write_text("empty_frame.csv", anipose(12, [](size_t f, size_t, int) {
    return f == 5 ? std::string("<empty>") : std::string();
  }));
  const KeypointTrack t = io::read_keypoints(path, KeypointFormat::anipose);
  ASSERT_EQ(t.num_frames(), 12u);
  EXPECT_EQ(t.frames[5], 5);
  EXPECT_EQ(observed_in_frame(t, 5), 0u);
  EXPECT_EQ(observed_in_frame(t, 6), 10u);
  // A file where no frame observes two points cannot have its units checked: an error that says to state them.
  const std::string none = test::write_text("all_empty.csv", anipose(12, [](size_t, size_t, int) { return std::string("<empty>"); }));
  const std::string msg = test::error_of([&] { io::read_keypoints(none, KeypointFormat::anipose); });
  EXPECT_NE(msg.find("all_empty.csv: cannot check the units: no frame has two observed points"), std::string::npos) << msg;
}

// Coincident keypoints: a few frames with every point at one place are read as they are (predict skips them:
// no heading); a file where most frames are so is refused as degenerate, not taken for metres.
TEST(ReliabilityNumbers, coincident_keypoints_are_read_and_a_degenerate_file_is_refused) {
  const std::string some = test::write_text("coincident_some.csv", anipose(12, [](size_t f, size_t, int c) {
    return f == 3 ? number(10.0 * c) : std::string();
  }));
  const KeypointTrack t = io::read_keypoints(some, KeypointFormat::anipose);
  EXPECT_EQ(observed_in_frame(t, 3), 10u);
  EXPECT_EQ(t.point(3, 0)[2], 20.f);
  EXPECT_EQ(t.point(3, 9)[2], 20.f);
  const std::string all = test::write_text("coincident_all.csv", anipose(12, [](size_t, size_t, int c) { return number(10.0 * c); }));
  const std::string msg = test::error_of([&] { io::read_keypoints(all, KeypointFormat::anipose); });
  EXPECT_NE(msg.find("coincident_all.csv: cannot check the units: in most frames every observed point is at the same place"),
            std::string::npos) << msg;
  EXPECT_EQ(msg.find("metres"), std::string::npos) << msg;
}

// A rat 10x larger or smaller than this one (170 mm from nose to tail base: 1.7 m, 17 mm) is still within the
// units check's window (a median body extent of 15-2000 mm) and is read as millimetres at its size; predict then
// sizes it from its keypoint lengths (test_reliability_cli). A file 100x off is refused as another unit.
TEST(ReliabilityNumbers, a_rat_ten_times_larger_or_smaller_is_read_at_its_size) {
  const KeypointTrack t = io::read_keypoints(test::write_text("rat_x1.csv", anipose(12)), KeypointFormat::anipose);
  const KeypointTrack big = io::read_keypoints(test::write_text("rat_x10.csv", anipose(12, {}, 10.0)), KeypointFormat::anipose);
  const KeypointTrack small = io::read_keypoints(test::write_text("rat_x0.1.csv", anipose(12, {}, 0.1)), KeypointFormat::anipose);
  const double e = io::median_body_extent(t);
  EXPECT_NEAR(e, 170.29, 0.01);
  EXPECT_NEAR(io::median_body_extent(big) / e, 10.0, 1e-5);
  EXPECT_NEAR(io::median_body_extent(small) / e, 0.1, 1e-5);
  EXPECT_EQ(big.source_units, "mm");
  EXPECT_EQ(small.source_units, "mm");
  std::string msg = test::error_of([&] { io::read_keypoints(test::write_text("rat_x100.csv", anipose(12, {}, 100.0)), KeypointFormat::anipose); });
  EXPECT_NE(msg.find("rat_x100.csv: does not look like millimetres"), std::string::npos) << msg;
  msg = test::error_of([&] { io::read_keypoints(test::write_text("rat_x0.01.csv", anipose(12, {}, 0.01)), KeypointFormat::anipose); });
  EXPECT_NE(msg.find("rat_x0.01.csv: looks like centimetres"), std::string::npos) << msg;
}

// The dataset format is ratbody's own: a coordinate that is no finite number, or one farther than 10 km, is an
// error naming the file, the line and the column, not a missing point.
TEST(ReliabilityNumbers, the_dataset_reader_refuses_coordinates_past_10_km) {
  data::Dataset d;
  d.fps = 30;
  d.keypoint_names = {"nose", "tail_base"};
  d.individuals.push_back({"rat", 8, "s", 0});
  d.keypoints.push_back({"s", 0, "rat", "nose", 100, 0, 40});
  d.keypoints.push_back({"s", 0, "rat", "tail_base", -70, 0, 30});
  const std::string ok = test::temp_path("far_dataset_ok");
  data::write_dataset(ok, d);
  EXPECT_EQ(data::read_dataset(ok).keypoints.size(), 2u);
  d.keypoints[1].y = 2e7;
  const std::string far = test::temp_path("far_dataset");
  data::write_dataset(far, d);
  const std::string msg = test::error_of([&] { data::read_dataset(far); });
  EXPECT_NE(msg.find("keypoints.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("y: '20000000.000' is farther than 10 km (1e7 mm) from the origin"), std::string::npos) << msg;
}

}  // namespace
}  // namespace ratbody
