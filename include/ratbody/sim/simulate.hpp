// The simulated RatDome end to end: individuals, behaviour sequences, the 15-camera dome, observation, and the
// dataset written in the ratbody format (docs/dataset-format.md).
#pragma once
#include <cstdint>
#include <functional>
#include <string>

namespace ratbody::sim {

struct SimulateOptions {
  std::string out;              // dataset directory (written into OUT.partial, then moved onto it: sim/staged_folder.hpp)
  std::string preset = "small"; // small | paper
  std::uint64_t seed = 1;
  int width = 0, height = 0;    // 0: the preset's resolution
  bool images = false;          // colour images besides masks
  bool depth = false;           // depth maps (OpenEXR, float mm along the optical axis, 0 off the rat)
  double keypoint_noise_mm = 0; // per-axis sigma of keypoint noise (0: ground truth)
  // Keypoint detector failures, 0..1: a keypoint is missing (no row) with probability dropout * (1 + the share
  // of cameras that do not see it), and always when fewer than two cameras see it. 0: none missing.
  double keypoint_dropout = 0;
  int frames = 0;               // 0: the preset's; otherwise frames per session (tests, quick looks)
  std::function<void(double fraction, const std::string& what)> progress;  // may be empty
};

struct SimulateSummary {
  int individuals = 0, sessions = 0, frames = 0, keypoint_rows = 0, marker_rows = 0, masks = 0, images = 0, depths = 0;
  int truth_marker_rows = 0;  // truth_markers.csv (rats without beads; 0 and no file when there are none)
};

SimulateSummary simulate(const SimulateOptions& opt);

// The 15 views of one frame of the preset's first session, with keypoints and markers drawn, as one PNG.
void contact_sheet(const SimulateOptions& opt, int frame, const std::string& png_path);

}  // namespace ratbody::sim
