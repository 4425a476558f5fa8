#include "ratbody/splat/video_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "ratbody/error.hpp"

namespace ratbody::splat {

struct VideoReader::State {
  std::string path;
  cv::VideoCapture capture;
  std::vector<std::string> images;  // a folder of images instead of a video file
  int width = 0, height = 0;
  long frames = 0, position = 0;
  double fps = 0;
};

VideoReader::VideoReader(const std::string& path) : s_(std::make_unique<State>()) {
  s_->path = path;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(path)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
      if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg")) s_->images.push_back(e.path().string());
    }
    std::sort(s_->images.begin(), s_->images.end());
    if (s_->images.empty()) throw InputError(path + ": a folder with no images (.png, .jpg) to read as a video");
    const Image first = read_image(s_->images.front());
    s_->width = first.width, s_->height = first.height;
    s_->frames = long(s_->images.size());
    return;
  }
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": no such video file");
  if (!s_->capture.open(path, cv::CAP_FFMPEG) || !s_->capture.isOpened())
    throw InputError(path + ": cannot be read as a video (OpenCV VideoCapture, FFmpeg)");
  s_->width = int(s_->capture.get(cv::CAP_PROP_FRAME_WIDTH));
  s_->height = int(s_->capture.get(cv::CAP_PROP_FRAME_HEIGHT));
  const double n = s_->capture.get(cv::CAP_PROP_FRAME_COUNT);
  s_->frames = std::isfinite(n) && n > 0 ? long(std::llround(n)) : 0;
  const double fps = s_->capture.get(cv::CAP_PROP_FPS);
  s_->fps = std::isfinite(fps) && fps > 0 ? fps : 0;
  if (s_->width <= 0 || s_->height <= 0 || s_->frames <= 0)
    throw InputError(path + ": the video states no frames or no frame size (" + std::to_string(s_->width) + "x" +
                     std::to_string(s_->height) + ", " + std::to_string(s_->frames) + " frames)");
}

VideoReader::~VideoReader() = default;

int VideoReader::width() const { return s_->width; }
int VideoReader::height() const { return s_->height; }
long VideoReader::frames() const { return s_->frames; }
double VideoReader::fps() const { return s_->fps; }
const std::string& VideoReader::path() const { return s_->path; }
long VideoReader::position() const { return s_->position; }

namespace {
[[noreturn]] void ended(const std::string& path, long position, long frames) {
  throw InputError(path + ": frame " + std::to_string(position) + " cannot be read (the video says it has " +
                   std::to_string(frames) + " frames)");
}
}  // namespace

Image VideoReader::next() {
  if (!s_->images.empty()) {
    if (s_->position >= s_->frames) ended(s_->path, s_->position, s_->frames);
    // read_image names the file when its size is not the first image's.
    return read_image(s_->images[size_t(s_->position++)], s_->width, s_->height);
  }
  cv::Mat m;
  if (s_->position >= s_->frames || !s_->capture.read(m) || m.empty()) ended(s_->path, s_->position, s_->frames);
  if (m.cols != s_->width || m.rows != s_->height || m.type() != CV_8UC3)
    throw InputError(s_->path + ": frame " + std::to_string(s_->position) + " is not " + std::to_string(s_->width) + "x" +
                     std::to_string(s_->height) + " 8-bit colour");
  Image im{m.cols, m.rows, std::vector<float>(size_t(m.cols) * m.rows * 3)};
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) {
      const cv::Vec3b& bgr = m.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) im.rgb[(size_t(y) * m.cols + x) * 3 + c] = float(bgr[2 - c]) / 255.0f;  // OpenCV is BGR
    }
  ++s_->position;
  return im;
}

void VideoReader::skip() {
  if (s_->position >= s_->frames || (s_->images.empty() && !s_->capture.grab())) ended(s_->path, s_->position, s_->frames);
  ++s_->position;
}

}  // namespace ratbody::splat
