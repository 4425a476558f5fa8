// splat::VideoFile: rendered frames streamed into an MP4 that OpenCV reads back (frame count, size, colours
// within the codec's loss), under its final name only once committed; bad sizes and names are errors naming
// the file, and nothing is left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"
#include "ratbody/splat/video.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::splat;
namespace fs = std::filesystem;

namespace {

// A flat colour that changes from frame to frame.
Image flat(int w, int h, float r, float g, float b) {
  Image im{w, h, std::vector<float>(size_t(w) * h * 3)};
  for (size_t i = 0; i < im.rgb.size(); i += 3) im.rgb[i] = r, im.rgb[i + 1] = g, im.rgb[i + 2] = b;
  return im;
}

std::string fresh_dir(const std::string& name) {
  const std::string d = test::temp_path(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(SplatVideo, FramesReadBackInOrderWithTheirColours) {
  const std::string dir = fresh_dir("video_ok"), path = dir + "/walk.mp4";
  const int W = 64, H = 48, n = 6;
  {
    VideoFile v(path, W, H, 25.0);
    for (int f = 0; f < n; ++f) v.add(flat(W, H, f / float(n - 1), 0.5f, 1.0f - f / float(n - 1)));
    EXPECT_FALSE(fs::exists(path)) << "visible before commit";
    v.commit();
    EXPECT_EQ(v.frames(), n);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(temporary_path(path)));
  cv::VideoCapture cap(path);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(int(cap.get(cv::CAP_PROP_FRAME_WIDTH)), W);
  EXPECT_EQ(int(cap.get(cv::CAP_PROP_FRAME_HEIGHT)), H);
  cv::Mat m;
  int f = 0;
  while (cap.read(m)) {
    ASSERT_LT(f, n);
    const cv::Scalar mean = cv::mean(m);  // BGR
    EXPECT_NEAR(mean[2], 255.0 * f / (n - 1), 12.0) << "red of frame " << f;
    EXPECT_NEAR(mean[1], 127.5, 12.0) << "green of frame " << f;
    EXPECT_NEAR(mean[0], 255.0 * (1.0 - f / double(n - 1)), 12.0) << "blue of frame " << f;
    ++f;
  }
  EXPECT_EQ(f, n);
}

TEST(SplatVideo, UncommittedOrBadVideosLeaveNothing) {
  const std::string dir = fresh_dir("video_bad");
  {
    VideoFile v(dir + "/killed.mp4", 32, 32, 30.0);
    v.add(flat(32, 32, 1, 0, 0));
  }  // destroyed before commit: an error or a kill between frames
  EXPECT_TRUE(fs::is_empty(dir));

  VideoFile v(dir + "/sizes.mp4", 32, 32, 30.0);
  const std::string msg = test::error_of([&] { v.add(flat(16, 32, 0, 0, 0)); });
  EXPECT_NE(msg.find("sizes.mp4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("16x32"), std::string::npos) << msg;
  EXPECT_NE(test::error_of([&] { v.commit(); }).find("no frames"), std::string::npos);

  EXPECT_NE(test::error_of([&] { VideoFile(dir + "/x.avi", 32, 32, 30.0); }).find(".mp4"), std::string::npos);
  EXPECT_NE(test::error_of([&] { VideoFile(dir + "/x.mp4", 0, 32, 30.0); }).find("x.mp4"), std::string::npos);
  EXPECT_NE(test::error_of([&] { VideoFile(dir + "/no/such/folder/x.mp4", 32, 32, 30.0); }).find("x.mp4"), std::string::npos);
}
