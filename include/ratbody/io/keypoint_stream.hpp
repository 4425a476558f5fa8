// A keypoint file read a chunk of frames at a time (issue 22: a 1,000,000-frame file is not held whole): the
// model's keypoints and the map's surface landmarks, as io::read_keypoints and io::landmark_track give them, in
// the same bytes and with the same errors.
//
//   io::KeypointStream s(path, io::KeypointFormat::automatic, map, options, /*landmarks=*/false);
//   io::KeypointTrack part;
//   while (s.next(256, part, nullptr)) use(part);   // part.frames: the chunk's frame numbers
//
// Streamed formats: the CSV ones (Anipose pose-3d CSV, DeepLabCut CSV). Opening reads the file through once
// (every row parsed and checked, so a bad row is an error before any chunk is given; the frame numbers kept, 4
// bytes a frame; each frame's body extent for the units check, 8 bytes), and three more times for the up-axis
// check when the up axis is automatic (its sums walk the frames in the file's order, as read_keypoints' do, so
// the check decides the same). Memory is then bounded by the chunk. The other formats (DANNCE .mat, HDF5, the
// ratbody dataset) are read whole on opening, as read_keypoints reads them, and handed out in chunks
// (streamed() is false): MAT v5 and HDF5 keep a frame's points apart (one array per coordinate, frames
// innermost), and the dataset's keypoints.csv is checked whole against the dataset's other files.
#pragma once
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ratbody/io/keypoints.hpp"

namespace ratbody::io {

class KeypointStream {
 public:
  // InputError as read_keypoints (and, with `landmarks`, landmark_track) would raise it, before any chunk.
  KeypointStream(const std::string& path, KeypointFormat format, const std::optional<KeypointMap>& map,
                 const KeypointReadOptions& options, bool landmarks);
  ~KeypointStream();
  KeypointStream(const KeypointStream&) = delete;
  KeypointStream& operator=(const KeypointStream&) = delete;

  bool streamed() const;
  // The file as read_keypoints describes it: keypoint_names (the model's), every frame number, source_format,
  // _path, _units, _up; no points (xyz and observed are empty).
  const KeypointTrack& about() const;
  // The map's surface landmark names (empty without `landmarks` or when the map has none).
  const std::vector<std::string>& landmark_names() const;
  // Replaces `keypoints` (and `landmarks`, when not null) with the next up to n >= 1 frames; false at the end.
  bool next(size_t n, KeypointTrack& keypoints, KeypointTrack* landmarks);
  void rewind();  // back to the first frame

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratbody::io
