// What the dome observes of one frame: per camera the rendered view, which markers each camera sees (in
// front: its face turned to the camera; not occluded: the z-buffer agrees with its depth), triangulated marker
// positions with ~1 mm noise (missing when fewer than two cameras see the bead), and keypoints with
// configurable detector-like noise.
#pragma once
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <vector>

#include "sim/dome.hpp"
#include "sim/individual.hpp"
#include "sim/raster.hpp"

namespace ratbody::sim {

struct ObserveOptions {
  double marker_noise_mm = 1.0;    // norm of the triangulation error, on average
  double keypoint_noise_mm = 0.0;  // per-axis standard deviation; 0 is ground truth
  double keypoint_outlier_rate = 0.0;  // chance a keypoint is off by a detector swap-like jump (15-30 mm)
  bool colour = false;
};

struct FrameObservation {
  std::vector<View> views;                      // one per camera
  std::vector<std::vector<char>> marker_seen;   // [camera][marker]
  std::vector<int> marker_cameras;              // number of cameras that see each marker
  std::vector<Eigen::Vector3d> marker_truth, marker_measured;  // measured valid where marker_cameras >= 2
  std::vector<Eigen::Vector3d> keypoint_truth, keypoint_measured;
};

// Vertex colours of a rat (fur, darker tail and paws), for colour images.
std::vector<Eigen::Vector3f> rat_colours(const Individual& ind);
std::array<std::uint8_t, 3> bead_rgb(const std::string& colour);

FrameObservation observe(const Individual& ind, const Surface& surface, const std::vector<Camera>& cams,
                         const ObserveOptions& opt, std::mt19937_64& rng);

}  // namespace ratbody::sim
