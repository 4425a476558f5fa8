// io::KeypointStream (issue 22 item 4): a keypoint file a chunk at a time gives what read_keypoints and
// landmark_track give, bit for bit, and the same errors, for the streamed CSV formats (Anipose, DeepLabCut CSV;
// made here from the DANNCE fixture, all 22 of its points) and for a format read whole (the DANNCE .mat).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "ratbody/error.hpp"
#include "ratbody/io/keypoint_stream.hpp"
#include "ratbody/io/keypoints.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::io;
using ratbody::test::write_text;

namespace {

const std::string kDannce = std::string(RATBODY_SHARED_DIR) + "/fixtures/dannce/save_data_AVG.mat";
const std::string kMap = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22.json";

std::string number(float v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// The fixture's points as an Anipose CSV or a DeepLabCut CSV (scale: e.g. 0.001 for a file in metres; flip: a
// file whose up axis is -z, turned 180 degrees about x). Every 10th frame's score is low (0.2), so --min-score has points to drop.
std::string write_csv(const std::string& name, bool dlc, double scale = 1, bool flip = false) {
  const KeypointMap map = read_keypoint_map(kMap);
  KeypointReadOptions o;
  o.up = UpAxis::pos_z;
  const KeypointTrack t = read_source_points(kDannce, KeypointFormat::dannce, &map, o);
  std::string text;
  if (dlc) {
    text = "scorer", text.reserve(1 << 20);
    for (size_t k = 0; k < t.num_keypoints(); ++k) text += ",s,s,s,s";
    text += "\nbodyparts";
    for (const auto& n : t.keypoint_names) text += "," + n + "," + n + "," + n + "," + n;
    text += "\ncoords";
    for (size_t k = 0; k < t.num_keypoints(); ++k) text += ",x,y,z,likelihood";
    text += "\n";
  } else {
    for (const auto& n : t.keypoint_names) text += n + "_x," + n + "_y," + n + "_z," + n + "_error," + n + "_ncams," + n + "_score,";
    text += "fnum\n";
  }
  for (size_t f = 0; f < t.num_frames(); ++f) {
    if (dlc) text += std::to_string(t.frames[f]) + ",";
    const std::string score = f % 10 == 3 ? "0.2" : "0.9";
    for (size_t k = 0; k < t.num_keypoints(); ++k) {
      float p[3] = {t.point(f, k)[0], t.point(f, k)[1], t.point(f, k)[2]};
      // flipped files stand their paws on a floor (z within 0.4 mm), so that the up-axis check can tell
      if (flip && t.keypoint_names[k].find("paw") != std::string::npos) p[2] = float(2 + 0.1 * double(f % 5));
      const float x = float(p[0] * scale), y = float((flip ? -p[1] : p[1]) * scale), z = float((flip ? -p[2] : p[2]) * scale);
      const std::string xyz = t.is_observed(f, k) ? number(x) + "," + number(y) + "," + number(z) : ",,";
      text += dlc ? xyz + "," + score + (k + 1 < t.num_keypoints() ? "," : "") : xyz + ",1.5,3," + score + ",";
    }
    text += dlc ? "\n" : std::to_string(t.frames[f]) + "\n";
  }
  return write_text(name, text);
}

// The stream's chunks, joined, against read_keypoints and landmark_track of the whole file.
void expect_same_as_whole(const std::string& path, const KeypointReadOptions& o, size_t chunk, bool expect_streamed) {
  const std::optional<KeypointMap> map = read_keypoint_map(kMap);
  const KeypointTrack whole = read_keypoints(path, KeypointFormat::automatic, map, o);
  const KeypointTrack marks = landmark_track(read_source_points(path, KeypointFormat::automatic, &*map, o), *map);
  KeypointStream s(path, KeypointFormat::automatic, map, o, true);
  EXPECT_EQ(s.streamed(), expect_streamed);
  EXPECT_EQ(s.about().keypoint_names, whole.keypoint_names);
  EXPECT_EQ(s.about().frames, whole.frames);
  EXPECT_EQ(s.about().source_format, whole.source_format);
  EXPECT_EQ(s.about().source_units, whole.source_units);
  EXPECT_EQ(s.about().source_up, whole.source_up);
  EXPECT_EQ(s.landmark_names(), marks.keypoint_names);
  ASSERT_FALSE(marks.keypoint_names.empty());
  for (int round = 0; round < 2; ++round) {  // and again after rewind
    KeypointTrack all, part, lm;
    std::vector<float> lm_xyz;
    size_t chunks = 0;
    while (s.next(chunk, part, &lm)) {
      ++chunks;
      ASSERT_LE(part.num_frames(), chunk);
      ASSERT_EQ(lm.frames, part.frames);
      all.frames.insert(all.frames.end(), part.frames.begin(), part.frames.end());
      all.xyz.insert(all.xyz.end(), part.xyz.begin(), part.xyz.end());
      all.observed.insert(all.observed.end(), part.observed.begin(), part.observed.end());
      lm_xyz.insert(lm_xyz.end(), lm.xyz.begin(), lm.xyz.end());
    }
    EXPECT_EQ(chunks, (whole.num_frames() + chunk - 1) / chunk);
    EXPECT_EQ(all.frames, whole.frames);
    EXPECT_EQ(all.observed, whole.observed);
    ASSERT_EQ(all.xyz.size(), whole.xyz.size());
    EXPECT_EQ(std::memcmp(all.xyz.data(), whole.xyz.data(), all.xyz.size() * sizeof(float)), 0);  // NaNs too
    ASSERT_EQ(lm_xyz.size(), marks.xyz.size());
    EXPECT_EQ(std::memcmp(lm_xyz.data(), marks.xyz.data(), lm_xyz.size() * sizeof(float)), 0);
    s.rewind();
  }
}

// The message read_keypoints gives, and the stream's.
std::pair<std::string, std::string> errors(const std::string& path, const KeypointReadOptions& o = {}) {
  const std::optional<KeypointMap> map = read_keypoint_map(kMap);
  std::string whole = "no error", streamed = "no error";
  try {
    read_keypoints(path, KeypointFormat::automatic, map, o);
  } catch (const InputError& e) {
    whole = e.what();
  }
  try {
    KeypointStream s(path, KeypointFormat::automatic, map, o, true);
  } catch (const InputError& e) {
    streamed = e.what();
  }
  return {whole, streamed};
}

}  // namespace

TEST(IoKeypointStream, csv_files_in_chunks_give_read_keypoints_bytes) {
  const std::string anipose = write_csv("stream_anipose.csv", false), dlc = write_csv("stream_dlc.csv", true);
  KeypointReadOptions o;  // up checked, units checked
  expect_same_as_whole(anipose, o, 7, true);
  expect_same_as_whole(dlc, o, 1000, true);
  o.min_score = 0.5;  // every 10th frame's points dropped
  expect_same_as_whole(anipose, o, 1, true);
  expect_same_as_whole(dlc, o, 64, true);
  const KeypointTrack t = read_keypoints(anipose, KeypointFormat::automatic, read_keypoint_map(kMap), o);
  EXPECT_FALSE(t.is_observed(3, 0));
  EXPECT_EQ(t.num_frames(), 1000u);
  KeypointReadOptions metres;
  metres.units = Units::m;
  metres.up = UpAxis::neg_z;  // converted and rotated per chunk as the whole file is
  expect_same_as_whole(write_csv("stream_anipose_m_flipped.csv", false, 0.001, true), metres, 300, true);
}

TEST(IoKeypointStream, a_format_read_whole_is_handed_out_in_chunks) {
  KeypointReadOptions o;
  o.up = UpAxis::pos_z;
  expect_same_as_whole(kDannce, o, 256, false);
}

TEST(IoKeypointStream, errors_are_read_keypoints_errors_before_any_chunk) {
  const std::string good = write_csv("stream_errors_good.csv", false);
  std::ifstream in(good);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto line_start = [&](int n) {
    size_t p = 0;
    for (int i = 1; i < n; ++i) p = text.find('\n', p) + 1;
    return p;
  };
  struct Case {
    std::string name, text;
    KeypointReadOptions o;
    std::string expect;  // part of the message
  };
  std::vector<Case> cases;
  {  // a bad number deep in the file: found on opening, naming its line
    std::string t = text;
    t.insert(line_start(800), "x");
    cases.push_back({"bad_number", t, {}, "line 800, column 1"});
  }
  {
    std::string t = text;
    t.insert(line_start(500), "\n");
    cases.push_back({"empty_line", t, {}, "line 500"});
  }
  cases.push_back({"truncated", text.substr(0, text.size() - 3), {}, "without a line break"});
  {  // frame 2's row twice (the second time at the end)
    const size_t a = line_start(3), b = line_start(4);
    cases.push_back({"repeat", text + text.substr(a, b - a), {}, "appears twice"});
  }
  cases.push_back({"header_only", text.substr(0, line_start(2)), {}, "holds no frames"});
  for (const Case& c : cases) {
    const std::string path = write_text("stream_err_" + c.name + ".csv", c.text);
    const auto [whole, streamed] = errors(path, c.o);
    EXPECT_NE(whole.find(c.expect), std::string::npos) << c.name << ": " << whole;
    EXPECT_EQ(streamed, whole) << c.name;
  }
  // Units and up axis, decided over the whole file.
  const auto [m_whole, m_streamed] = errors(write_csv("stream_err_metres.csv", true, 0.001));
  EXPECT_NE(m_whole.find("looks like metres"), std::string::npos) << m_whole;
  EXPECT_EQ(m_streamed, m_whole);
  const auto [y_whole, y_streamed] = errors(write_csv("stream_err_flipped.csv", false, 1, true));
  EXPECT_NE(y_whole.find("+z is not up"), std::string::npos) << y_whole;
  EXPECT_EQ(y_streamed, y_whole);
}
