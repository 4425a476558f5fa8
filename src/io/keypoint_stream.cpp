// A keypoint file a chunk at a time (include/ratbody/io/keypoint_stream.hpp): read_source_points' steps (its
// checks, units, far points, up axis), apply_map and landmark_track, done per chunk on the CSV readers' rows.
#include "ratbody/io/keypoint_stream.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/io_util.hpp"
#include "io/keypoint_readers.hpp"

namespace ratbody::io {

struct KeypointStream::Impl {
  std::string path;
  KeypointFormat format;
  std::optional<KeypointMap> map;
  KeypointReadOptions o;
  bool landmarks = false;
  KeypointTrack about;
  std::vector<std::string> landmark_names;
  // Streamed: the rows and what to do to each chunk of them.
  std::unique_ptr<detail::CsvKeypointRows> rows;
  std::vector<std::string> source_names;
  double scale = 1;
  // Read whole: the model's track and the landmarks', and the next frame to hand out.
  KeypointTrack whole, whole_landmarks;
  size_t at = 0;

  std::unique_ptr<detail::CsvKeypointRows> open() const {
    return format == KeypointFormat::anipose ? detail::open_anipose_csv(path, o) : detail::open_dlc_csv(path, o);
  }

  // The next up to n rows of the file, in its units (as the reader gives them), with its names.
  bool raw(size_t n, KeypointTrack& t) {
    t.keypoint_names = source_names;
    t.frames.clear(), t.xyz.clear(), t.observed.clear();
    t.source_format = about.source_format, t.source_path = path;
    while (t.frames.size() < n && rows->next(t)) {
    }
    return !t.frames.empty();
  }

  // The next up to n frames as read_source_points gives them.
  bool source(size_t n, KeypointTrack& t) {
    if (!raw(n, t)) return false;
    t.source_units = about.source_units, t.source_up = about.source_up;
    detail::finish_points(t, scale, o.up);
    return true;
  }
};

namespace {

KeypointTrack slice(const KeypointTrack& t, size_t a, size_t b) {
  KeypointTrack s = t;
  const size_t K = t.num_keypoints();
  s.frames.assign(t.frames.begin() + static_cast<std::ptrdiff_t>(a), t.frames.begin() + static_cast<std::ptrdiff_t>(b));
  s.xyz.assign(t.xyz.begin() + static_cast<std::ptrdiff_t>(a * K * 3), t.xyz.begin() + static_cast<std::ptrdiff_t>(b * K * 3));
  s.observed.assign(t.observed.begin() + static_cast<std::ptrdiff_t>(a * K), t.observed.begin() + static_cast<std::ptrdiff_t>(b * K));
  return s;
}

// read_source_points' "appears twice": the frame whose second row comes first in the file.
void check_distinct(const std::string& path, const std::vector<int>& frames) {
  std::vector<std::pair<int, size_t>> by_number(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) by_number[i] = {frames[i], i};
  std::sort(by_number.begin(), by_number.end());
  size_t first_repeat = frames.size();
  for (size_t i = 1; i < by_number.size(); ++i)
    if (by_number[i].first == by_number[i - 1].first) first_repeat = std::min(first_repeat, by_number[i].second);
  if (first_repeat < frames.size()) detail::fail(path, "", "frame " + std::to_string(frames[first_repeat]) + " appears twice");
}

}  // namespace

KeypointStream::KeypointStream(const std::string& path, KeypointFormat format, const std::optional<KeypointMap>& map,
                               const KeypointReadOptions& o, bool landmarks)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.path = path, s.map = map, s.o = o, s.landmarks = landmarks && map && !map->landmarks.empty();
  const bool csv = [&] {
    if (o.min_score < 0 || !std::isfinite(o.min_score)) return false;  // read_keypoints says why
    const KeypointFormat f = format == KeypointFormat::automatic ? detect_keypoint_format(path) : format;
    s.format = f;
    if (f == KeypointFormat::anipose) return true;
    if (f != KeypointFormat::dlc) return false;
    const std::string ext = std::filesystem::path(path).extension().string();
    return !(ext == ".h5" || ext == ".hdf5" || ext == ".H5" || ext == ".HDF5");
  }();
  if (!csv || !std::filesystem::exists(path)) {  // read whole (read_source_points' own errors where it is no file)
    const KeypointTrack src = read_source_points(path, format, map ? &*map : nullptr, o);
    s.whole = apply_map(src, map);
    if (o.up == UpAxis::automatic) check_up_axis(s.whole);
    if (s.landmarks) s.whole_landmarks = landmark_track(src, *map);
    s.about = s.whole;
    s.about.xyz.clear(), s.about.observed.clear();
    s.landmark_names = s.whole_landmarks.keypoint_names;
    return;
  }
  // Pass 1: every row parsed and checked; the frame numbers and each frame's extent (in the file's units) kept.
  s.rows = s.open();
  s.source_names = s.rows->names();
  s.about.source_format = format_name(s.format), s.about.source_path = path;
  std::vector<double> extents;
  {
    KeypointTrack t;
    std::vector<const float*> scratch;
    double e;
    while (s.raw(4096, t)) {
      s.about.frames.insert(s.about.frames.end(), t.frames.begin(), t.frames.end());
      for (size_t f = 0; f < t.num_frames(); ++f)
        if (detail::frame_extent(t, f, scratch, e)) extents.push_back(e);
    }
  }
  if (s.about.frames.empty()) detail::fail(path, "", "holds no frames");
  check_distinct(path, s.about.frames);
  if (map && !map->source_keypoints.empty() && map->source_keypoints != s.source_names)
    detail::fail(path, "", "its points (" + detail::join(s.source_names) + ") are not the map's source_keypoints, in the same order");
  s.scale = detail::units_scale(path, o, [&] { return detail::median_of(std::move(extents)); }, s.about.source_units);
  static const char* up_names[] = {"+z", "+z", "-z", "+y", "-y", "+x", "-x"};
  s.about.source_up = up_names[static_cast<int>(o.up)];
  // The names (and apply_map's errors) from a track of no frames with the file's names.
  KeypointTrack none;
  none.keypoint_names = s.source_names, none.source_path = path;
  const KeypointTrack mapped = apply_map(none, map);
  s.about.keypoint_names = mapped.keypoint_names;
  if (o.up == UpAxis::automatic)
    detail::check_up_axis_over(path, s.about.keypoint_names, [&](const std::function<void(const KeypointTrack&)>& use) {
      rewind();
      KeypointTrack part;
      while (next(4096, part, nullptr)) use(part);
    });
  if (s.landmarks) s.landmark_names = landmark_track(none, *map).keypoint_names;
  rewind();
}

KeypointStream::~KeypointStream() = default;

bool KeypointStream::streamed() const { return impl_->rows != nullptr; }
const KeypointTrack& KeypointStream::about() const { return impl_->about; }
const std::vector<std::string>& KeypointStream::landmark_names() const { return impl_->landmark_names; }

bool KeypointStream::next(size_t n, KeypointTrack& keypoints, KeypointTrack* landmarks) {
  Impl& s = *impl_;
  if (n == 0) throw InputError("KeypointStream::next: a chunk of 0 frames");
  if (!s.rows) {
    const size_t a = s.at, b = std::min(s.whole.num_frames(), s.at + n);
    if (a >= b) return false;
    keypoints = slice(s.whole, a, b);
    if (landmarks) *landmarks = s.landmarks ? slice(s.whole_landmarks, a, b) : KeypointTrack{};
    s.at = b;
    return true;
  }
  KeypointTrack src;
  if (!s.source(n, src)) return false;
  keypoints = apply_map(src, s.map);
  if (landmarks) *landmarks = s.landmarks ? landmark_track(src, *s.map) : KeypointTrack{};
  return true;
}

void KeypointStream::rewind() {
  Impl& s = *impl_;
  s.at = 0;
  if (s.rows) s.rows = s.open();
}

}  // namespace ratbody::io
