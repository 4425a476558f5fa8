// The per-format keypoint readers (internal). Each returns the file's own points in the file's units, with
// NaN / low-score points already marked missing; read_source_points checks and converts the units.
#pragma once
#include <functional>
#include <memory>
#include <string>

#include "ratbody/io/keypoints.hpp"

namespace ratbody::io::detail {

// A CSV keypoint file (Anipose, DeepLabCut CSV) a frame at a time: opening reads and checks the header (and the
// whole file's line structure, io_util's LineReader); next() parses and checks one data row as the whole-file
// reader does (it is what the whole-file reader runs), so a streamed read meets the same points and errors.
class CsvKeypointRows {
 public:
  virtual ~CsvKeypointRows() = default;
  const std::vector<std::string>& names() const { return names_; }
  // Appends the next frame to t (its number, K x 3 points, K observed flags); false after the last.
  virtual bool next(KeypointTrack& t) = 0;

 protected:
  std::vector<std::string> names_;
};
std::unique_ptr<CsvKeypointRows> open_anipose_csv(const std::string& path, const KeypointReadOptions& o);
std::unique_ptr<CsvKeypointRows> open_dlc_csv(const std::string& path, const KeypointReadOptions& o);

KeypointTrack read_anipose_csv(const std::string& path, const KeypointReadOptions& o);
KeypointTrack read_dlc_csv(const std::string& path, const KeypointReadOptions& o);
KeypointTrack read_dlc_h5(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o);
KeypointTrack read_dannce_mat(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o);
KeypointTrack read_sleap_h5(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o);
KeypointTrack read_ratbody_dataset(const std::string& path, const KeypointReadOptions& o);

// read_source_points' steps, for io::KeypointStream, which does them a chunk at a time.
// A frame's body extent (median_body_extent's per-frame value); false where the frame has fewer than 2 points.
bool frame_extent(const KeypointTrack& t, size_t f, std::vector<const float*>& scratch, double& extent);
double median_of(std::vector<double> values);  // NaN when empty
// The factor to mm: the units stated, or checked by `median_extent` (an InputError naming `path` otherwise).
double units_scale(const std::string& path, const KeypointReadOptions& o, const std::function<double()>& median_extent,
                   std::string& units);
// To mm, far points missing, `up` rotated onto +z.
void finish_points(KeypointTrack& t, double scale, UpAxis up);
// check_up_axis over a track given in parts: `each(f)` calls f on every part, in order (it is called up to 3 times).
using TrackPasses = std::function<void(const std::function<void(const KeypointTrack&)>&)>;
void check_up_axis_over(const std::string& path, const std::vector<std::string>& names, const TrackPasses& each);

// Names for a file that stores none: the map's source_keypoints, which must count `k` points.
std::vector<std::string> names_from_map(const std::string& path, const KeypointMap* map, size_t k,
                                        const std::string& what);

}  // namespace ratbody::io::detail
