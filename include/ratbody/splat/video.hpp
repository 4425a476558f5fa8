// An MP4 video of rendered images (OpenCV's VideoWriter, MPEG-4 Part 2 'mp4v', which Debian's OpenCV writes
// through FFmpeg), streamed frame by frame so a long session is never held in memory. The file is written under
// a temporary name beside it and renamed by commit(); a writer destroyed before commit() (an error, a kill
// between frames) leaves nothing under the final name.
#pragma once
#include <memory>
#include <string>

#include "ratbody/splat/camera.hpp"

namespace ratbody::splat {

class VideoFile {
 public:
  // InputError naming `path` when it does not end in .mp4, the size or fps is not positive, or the encoder
  // cannot open the file.
  VideoFile(const std::string& path, int width, int height, double fps);
  ~VideoFile();
  VideoFile(const VideoFile&) = delete;
  VideoFile& operator=(const VideoFile&) = delete;

  // One frame (width × height, RGB in [0, 1]; other sizes are an InputError naming the path).
  void add(const Image& frame);
  // Closes the file and renames it into place; at least one frame must have been added.
  void commit();
  int frames() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace ratbody::splat
