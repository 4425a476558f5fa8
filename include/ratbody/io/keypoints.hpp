// Reading the 3D keypoints that labs already have (docs/input-formats.md): Anipose pose-3d CSV, DANNCE
// predictions (.mat, v5 and v7.3), sleap-anipose points3d.h5, DeepLabCut 3D CSV / HDF5 (pandas "table"), and
// the ratbody dataset format. Every reader returns the same KeypointTrack, in millimetres.
//
// Two steps: read_source_points gives the file's own points (its names, in its order); a KeypointMap (JSON,
// assets/maps/) then says which of them is which of the model's 10 keypoints. read_keypoints does both.
// Points the user's skeleton does not have are missing (observed = 0, xyz NaN), never invented; points with a
// NaN or infinite coordinate (or one past float's range), points farther than 10 km (1e7 mm) from the origin
// and points whose score is below KeypointReadOptions::min_score are missing too (docs/reliability.md).
//
// Units are checked: the median body extent (largest distance between two observed points of a frame,
// median over frames) of a millimetre file is tens to hundreds; a file that looks like metres or centimetres
// is an InputError saying so, unless the caller states the units (then they are converted to mm). The up
// axis is checked the same way (+z up; see check_up_axis) unless the caller names the file's up axis.
//
//   auto map = io::read_keypoint_map("assets/maps/dannce_mouse22.json");
//   io::KeypointReadOptions opt;                       // opt.units, opt.up, opt.min_score, opt.track, ...
//   io::KeypointTrack kp = io::read_keypoints(path, io::KeypointFormat::automatic, map, opt);
//   for (size_t f = 0; f < kp.num_frames(); ++f)       // kp.frames[f]: the file's frame number
//     if (kp.is_observed(f, 0)) use(kp.point(f, 0));   // nose, mm, +z up
//
// Strict: any problem is a ratbody::InputError whose message starts with the file and names the line and
// column (CSV), the dataset or variable (HDF5, MAT) or the field (JSON), and what was expected.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ratbody::io {

// The model's keypoints, in the model's order.
inline constexpr std::array<const char*, 10> kModelKeypoints = {
    "nose",           "eye_left",        "eye_right",     "ear_left",       "ear_right",
    "paw_front_left", "paw_front_right", "paw_back_left", "paw_back_right", "tail_base"};
std::vector<std::string> model_keypoint_names();

struct KeypointTrack {
  std::vector<std::string> keypoint_names;  // K names, in order (the model's after mapping)
  std::vector<int> frames;                  // F frame numbers, as the file numbers them
  std::vector<float> xyz;                   // F × K × 3, mm; NaN where not observed
  std::vector<uint8_t> observed;            // F × K, 1 = observed
  std::string source_format;                // "ratbody", "anipose", "dannce", "sleap" or "dlc"
  std::string source_path;
  std::string source_units;                 // units of the file: "mm" (checked or stated), "cm" or "m" (converted)
  std::string source_up;                    // the file's up axis: "+z" (checked or stated), or the one rotated onto +z

  size_t num_frames() const { return frames.size(); }
  size_t num_keypoints() const { return keypoint_names.size(); }
  // Position of keypoint k in frame index f (not frame number); NaN when not observed.
  const float* point(size_t f, size_t k) const { return xyz.data() + 3 * (f * keypoint_names.size() + k); }
  bool is_observed(size_t f, size_t k) const { return observed[f * keypoint_names.size() + k] != 0; }
};

enum class KeypointFormat { automatic, ratbody, anipose, dannce, sleap, dlc };
// "auto" | "ratbody" | "anipose" | "dannce" | "sleap" | "dlc"; anything else is an InputError.
KeypointFormat parse_keypoint_format(const std::string& name);
std::string format_name(KeypointFormat f);
// By what the file is: a directory or a keypoints.csv with the dataset header is ratbody; .mat is DANNCE;
// .h5/.hdf5 with a `tracks` dataset is sleap-anipose, with a pandas group is DLC; .csv whose first field is
// `scorer` is DLC, with `fnum` and `*_x` columns Anipose. Anything else is an InputError.
KeypointFormat detect_keypoint_format(const std::string& path);

// Which of the user's points is which model keypoint. JSON (assets/maps/README.md):
//   {"format": "ratbody-keypoint-map", "version": 1, "skeleton": "DANNCE mouse22",
//    "source_keypoints": ["EarL", "EarR", "Snout", ...],          // optional: the file's points in file order
//    "keypoints": {"nose": "Snout", "eye_left": null, ...}}       // all 10 model names; null = not available
// source_keypoints is required for files that store no names (DANNCE predictions, sleap-anipose points3d.h5,
// DLC HDF5); for files with names it must equal the file's names when given.
struct KeypointMap {
  std::string skeleton;
  std::vector<std::string> source_keypoints;
  std::array<std::string, 10> sources;  // per model keypoint, the user's point name; "" = the user has none
  // Optional "surface_landmarks": {"tail_middle": "Tail(mid)", ...}: places of the model's surface beyond its ten
  // keypoints (model/surface_landmarks.hpp names them) and the user's points that mark them; they bound the dense
  // surface. (landmark, user's point) pairs in the file's order.
  std::vector<std::pair<std::string, std::string>> landmarks;
};
KeypointMap read_keypoint_map(const std::string& path);
// `origin` names the text in error messages (a path).
KeypointMap parse_keypoint_map(const std::string& json_text, const std::string& origin);

enum class Units { automatic, mm, cm, m };
// "auto" | "mm" | "cm" | "m".
Units parse_units(const std::string& name);

// Which of the file's axes points up (against gravity). ratbody's world is +z up; a file with another up axis
// is rotated (a proper rotation, no mirroring) so that this axis becomes +z. `automatic` keeps the axes and
// checks them (check_up_axis): a file whose floor is not under +z is an InputError naming the axis that
// looks up.
enum class UpAxis { automatic, pos_z, neg_z, pos_y, neg_y, pos_x, neg_x };
// "auto" | "+z" | "-z" | "+y" | "-y" | "+x" | "-x" ("z" means "+z").
UpAxis parse_up_axis(const std::string& name);

struct KeypointReadOptions {
  Units units = Units::automatic;  // automatic: check that the file is in mm; otherwise convert from these units
  UpAxis up = UpAxis::automatic;   // automatic: check that +z is up; otherwise rotate this axis onto +z
  // A point whose score is below this is missing: Anipose `_score`, DANNCE `p_max`, DLC `likelihood`.
  // Formats without scores ignore it. 0 keeps every finite point.
  double min_score = 0;
  int track = 0;               // sleap-anipose: which track of `tracks` [frames, tracks, nodes, 3]
  std::string session;         // ratbody dataset: which session ("" = the only one)
  std::string individual;      // ratbody dataset / multi-animal DLC: which individual ("" = the only one)
};

// The file's own points: its names (or map->source_keypoints where the file has none), frames and positions
// in mm, rotated to +z up when options.up names an axis (the automatic up check needs the model's
// keypoints and is done by read_keypoints). `map` may be null; then files without names are an InputError.
KeypointTrack read_source_points(const std::string& path, KeypointFormat format, const KeypointMap* map,
                                 const KeypointReadOptions& options = {});

// The model's 10 keypoints from a source track. With no map, the source must have the model's names.
KeypointTrack apply_map(const KeypointTrack& source, const std::optional<KeypointMap>& map);

// The map's surface landmarks as a track: keypoint_names are the landmark names, the points the user's points the
// map names (NaN and not observed where the file has them missing). InputError naming the point when the file has
// none of that name. An empty track (no names) when the map has no landmarks.
KeypointTrack landmark_track(const KeypointTrack& source, const KeypointMap& map);

// read_source_points, apply_map, and with options.up automatic check_up_axis: the model's 10 keypoints,
// frames × 10 × 3 mm, +z up.
KeypointTrack read_keypoints(const std::string& path, KeypointFormat format = KeypointFormat::automatic,
                             const std::optional<KeypointMap>& map = std::nullopt,
                             const KeypointReadOptions& options = {});

// Throws InputError (naming the track's file) when +z is not up. The paws stand on the floor: over all frames
// the direction in which the observed paw keypoints spread least is the floor normal, oriented towards the
// head (median over frames); +z must lie within 45° of it. Where the paws do not lie on a plane (least
// spread not under a quarter of the next), or no head or fewer than 3 paw points are observed, the check
// cannot tell and passes.
void check_up_axis(const KeypointTrack& model_track);

// Median over frames (with at least two observed points) of the largest distance between two observed
// points, in the track's units; NaN when no frame has two observed points. The units check uses it.
double median_body_extent(const KeypointTrack& track);

}  // namespace ratbody::io
