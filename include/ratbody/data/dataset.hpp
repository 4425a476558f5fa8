// The ratbody dataset format (docs/dataset-format.md): what the simulator writes and what a lab brings.
// DIR/dataset.json, individuals.csv, keypoints.csv, markers.csv, and optionally splits.json, calibration.toml,
// masks/, images/, canonical.ply. The reader is strict: any malformed file is an InputError naming the file
// and the line (CSV) or the field / line (JSON).
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ratbody/data/calibration.hpp"

namespace ratbody::data {

struct IndividualRow {
  std::string individual;
  double age_weeks = 0;
  std::string reference_session;
  int reference_frame = 0;
};

struct KeypointRow {
  std::string session;
  int frame = 0;
  std::string individual, keypoint;
  double x = 0, y = 0, z = 0;
};

struct MarkerRow {
  std::string session;
  int frame = 0;
  std::string individual, marker;  // marker empty exactly when label is unlabelled
  double x = 0, y = 0, z = 0;
  std::string label;  // manual | semi_auto | unlabelled
};

struct FrameRange {
  std::string session;
  int first = 0, last = 0;  // inclusive
};

struct Split {
  std::vector<FrameRange> train, val, test, train_semi_auto;
};

struct Dataset {
  double fps = 60;
  std::vector<std::string> keypoint_names;
  std::vector<IndividualRow> individuals;
  std::vector<KeypointRow> keypoints;
  std::vector<MarkerRow> markers;
  std::map<std::string, Split> splits;  // empty: no splits.json
  std::optional<Calibration> calibration;
};

Dataset read_dataset(const std::string& dir);
// Writes the tables (and splits.json / calibration.toml when present), each to a temporary name then renamed.
void write_dataset(const std::string& dir, const Dataset& d);

// DIR/truth_markers.csv (optional; simulator-only ground truth for scoring rats that carry no beads): where
// the marker-bearing rats' markers would be on another rat. `marker` is "<source individual>/<marker id>"
// (the model's point names), `individual` the rat the place is on; observed like beads (seen by two cameras
// or more, ~1 mm triangulation error; an absent row was not seen). Never training data.
struct TruthMarkerRow {
  std::string session;
  int frame = 0;
  std::string individual, marker;
  double x = 0, y = 0, z = 0;
};
inline constexpr const char* kTruthMarkersFile = "truth_markers.csv";
// Written to a temporary name then renamed, with the other tables' number format (three decimals).
void write_truth_markers(const std::string& dir, const std::vector<TruthMarkerRow>& rows);
// Strict reader of DIR/truth_markers.csv, checked against the dataset `d` read from the same DIR: individuals
// and the source individual of each marker in individuals.csv, sessions with rows, a marker at most once per
// (session, frame, individual). Errors name the file, the line and the field. Empty when there is no file.
std::vector<TruthMarkerRow> read_truth_markers(const std::string& dir, const Dataset& d);

// Path of a mask or image: DIR/masks/SESSION/CAMERA/FRAME.png, FRAME zero-padded to 6 digits.
std::string frame_image_path(const std::string& dir, const std::string& kind, const std::string& session,
                             const std::string& camera, int frame);

}  // namespace ratbody::data
