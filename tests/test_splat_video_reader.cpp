// splat::VideoReader: an MP4 that VideoFile wrote reads back frame by frame with its size, count, rate and colours
// (within the codec's loss); a folder of images reads as a video in name order; reading past the end, a missing
// file, an empty folder and an image of another size are InputErrors naming the file.
#include <gtest/gtest.h>

#include <filesystem>

#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/video.hpp"
#include "ratbody/splat/video_reader.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::splat;
namespace fs = std::filesystem;

namespace {

Image flat(int w, int h, float r, float g, float b) {
  Image im{w, h, std::vector<float>(size_t(w) * h * 3)};
  for (size_t i = 0; i < im.rgb.size(); i += 3) im.rgb[i] = r, im.rgb[i + 1] = g, im.rgb[i + 2] = b;
  return im;
}

double mean(const Image& im, int channel) {
  double s = 0;
  for (size_t i = size_t(channel); i < im.rgb.size(); i += 3) s += im.rgb[i];
  return s / double(im.rgb.size() / 3);
}

std::string fresh_dir(const std::string& name) {
  const std::string d = test::temp_path(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(SplatVideoReader, ReadsWhatVideoFileWrote) {
  const std::string dir = fresh_dir("video_reader_mp4"), path = dir + "/walk.mp4";
  const int n = 5;
  {
    VideoFile v(path, 48, 32, 25.0);
    for (int f = 0; f < n; ++f) v.add(flat(48, 32, f / float(n - 1), 0.5f, 1.0f - f / float(n - 1)));
    v.commit();
  }
  VideoReader r(path);
  EXPECT_EQ(r.width(), 48);
  EXPECT_EQ(r.height(), 32);
  EXPECT_EQ(r.frames(), n);
  EXPECT_DOUBLE_EQ(r.fps(), 25.0);
  r.skip();
  for (int f = 1; f < n; ++f) {
    const Image im = r.next();
    EXPECT_NEAR(mean(im, 0), f / double(n - 1), 0.05) << "red of frame " << f;
    EXPECT_NEAR(mean(im, 2), 1.0 - f / double(n - 1), 0.05) << "blue of frame " << f;
  }
  EXPECT_EQ(r.position(), n);
  const std::string msg = test::error_of([&] { r.next(); });
  EXPECT_NE(msg.find("walk.mp4: frame 5"), std::string::npos) << msg;
  EXPECT_NE(test::error_of([&] { VideoReader(dir + "/missing.mp4"); }).find("missing.mp4: no such video file"), std::string::npos);
  test::write_text("video_reader_mp4/not_a_video.mp4", "hello");
  EXPECT_NE(test::error_of([&] { VideoReader(dir + "/not_a_video.mp4"); }).find("not_a_video.mp4"), std::string::npos);
}

TEST(SplatVideoReader, AFolderOfImagesIsAVideoInNameOrder) {
  const std::string dir = fresh_dir("video_reader_folder");
  write_png(dir + "/000002.png", flat(20, 10, 0, 0, 1));
  write_png(dir + "/000000.png", flat(20, 10, 1, 0, 0));
  write_png(dir + "/000001.png", flat(20, 10, 0, 1, 0));
  test::write_text("video_reader_folder/notes.txt", "not a frame");
  VideoReader r(dir);
  EXPECT_EQ(r.frames(), 3);
  EXPECT_EQ(r.width(), 20);
  EXPECT_EQ(r.fps(), 0.0);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(mean(r.next(), f), 1.0) << f;  // red, green, blue: exact (PNG)
  EXPECT_NE(test::error_of([&] { r.next(); }).find("frame 3"), std::string::npos);

  write_png(dir + "/000003.png", flat(10, 10, 1, 1, 1));
  VideoReader s(dir);
  for (int f = 0; f < 3; ++f) s.skip();
  EXPECT_NE(test::error_of([&] { s.next(); }).find("000003.png"), std::string::npos);
  const std::string empty = fresh_dir("video_reader_empty");
  EXPECT_NE(test::error_of([&] { VideoReader{empty}; }).find("no images"), std::string::npos);
}
