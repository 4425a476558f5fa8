// A lab's video read frame by frame (OpenCV's VideoCapture, through FFmpeg): the reading twin of video.hpp, so a
// long session is never held in memory. The size, frame count and frame rate are the container's; reading checks
// that every frame it promised is there. A folder of images (.png, .jpg, .jpeg: one per frame, in name order, all of
// one size) is read as a video too, with no frame rate.
#pragma once
#include <memory>
#include <string>

#include "ratbody/splat/camera.hpp"

namespace ratbody::splat {

class VideoReader {
 public:
  // InputError naming `path` when it is missing or cannot be decoded, or says it has no frames (a folder: holds no
  // image).
  explicit VideoReader(const std::string& path);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  int width() const;
  int height() const;
  long frames() const;  // as the container states it
  double fps() const;   // 0 when the container states none
  const std::string& path() const;

  // The next frame, RGB in [0, 1]. InputError naming the path and the frame when it ends before frames().
  Image next();
  // Passes over the next frame without converting it (same check).
  void skip();
  long position() const;  // frames read or skipped so far

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace ratbody::splat
