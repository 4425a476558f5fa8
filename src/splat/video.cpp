#include "ratbody/splat/video.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"

namespace ratbody::splat {

struct VideoFile::State {
  std::string path, tmp;
  int width = 0, height = 0, frames = 0;
  cv::VideoWriter writer;
  bool committed = false;
};

VideoFile::VideoFile(const std::string& path, int width, int height, double fps) : s_(std::make_unique<State>()) {
  if (std::filesystem::path(path).extension() != ".mp4") throw InputError(path + ": a video's name must end in .mp4");
  if (width <= 0 || height <= 0 || !(fps > 0) || !std::isfinite(fps))
    throw InputError(path + ": a video needs a positive size and frame rate");
  s_->path = path;
  s_->tmp = temporary_path(path);  // keeps .mp4: VideoWriter picks the container by it
  s_->width = width, s_->height = height;
  if (!s_->writer.open(s_->tmp, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, cv::Size(width, height), true)) {
    std::error_code ec;
    std::filesystem::remove(s_->tmp, ec);
    throw InputError(path + ": cannot open an MP4 encoder for it (OpenCV VideoWriter, mp4v)");
  }
}

VideoFile::~VideoFile() {
  if (!s_ || s_->committed) return;
  s_->writer.release();
  std::error_code ec;
  std::filesystem::remove(s_->tmp, ec);
}

void VideoFile::add(const Image& frame) {
  if (s_->committed) throw InputError(s_->path + ": the video is already complete");
  if (frame.width != s_->width || frame.height != s_->height || frame.rgb.size() != size_t(frame.width) * frame.height * 3)
    throw InputError(s_->path + ": frame " + std::to_string(s_->frames) + " is " + std::to_string(frame.width) + "x" +
                     std::to_string(frame.height) + ", the video is " + std::to_string(s_->width) + "x" + std::to_string(s_->height));
  cv::Mat m(s_->height, s_->width, CV_8UC3);
  for (int y = 0; y < s_->height; ++y)
    for (int x = 0; x < s_->width; ++x)
      for (int c = 0; c < 3; ++c) {
        const float v = frame.rgb[(size_t(y) * s_->width + x) * 3 + c];
        const float cl = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
        m.at<cv::Vec3b>(y, x)[2 - c] = static_cast<unsigned char>(std::lround(cl * 255));  // OpenCV is BGR
      }
  s_->writer.write(m);
  ++s_->frames;
}

void VideoFile::commit() {
  if (s_->committed) return;
  if (s_->frames == 0) throw InputError(s_->path + ": no frames to write");
  s_->writer.release();
  // The encoder wrote the very temporary the helper uses for this path: it checks the file and renames it.
  write_file_atomically_via(s_->path, [&](const std::string& tmp) { return tmp == s_->tmp; });
  s_->committed = true;
}

int VideoFile::frames() const { return s_->frames; }

}  // namespace ratbody::splat
