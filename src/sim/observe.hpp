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
  // Detector failures: a keypoint is missing with probability dropout * (1 + h), h the share of the cameras
  // that do not see it (hidden behind the body or facing away), and always when fewer than two see it (no
  // triangulation). 0: every keypoint is observed.
  double keypoint_dropout = 0.0;
  bool colour = false;
  // Virtual points (simulator-only ground truth, truth_markers.csv): places (face, barycentric) on the skin
  // seen exactly as beads are (the same camera test), but never drawn and given no noise here, so the
  // views and every random draw of `rng` stay as they are without them. May be null.
  const std::vector<Marker>* virtual_points = nullptr;
};

struct FrameObservation {
  std::vector<View> views;                      // one per camera
  std::vector<std::vector<char>> marker_seen;   // [camera][marker]
  std::vector<int> marker_cameras;              // number of cameras that see each marker
  std::vector<Eigen::Vector3d> marker_truth, marker_measured;  // measured valid where marker_cameras >= 2
  std::vector<Eigen::Vector3d> keypoint_truth, keypoint_measured;
  std::vector<char> keypoint_observed;          // 0: missing in this frame (detector dropout)
  std::vector<int> keypoint_cameras;            // cameras that see each keypoint (counted only with dropout)
  std::vector<Eigen::Vector3d> virtual_truth;   // ObserveOptions::virtual_points on this surface
  std::vector<int> virtual_cameras;             // cameras that see each of them
};

// Vertex colours of a rat (fur, darker tail and paws), for colour images.
std::vector<Eigen::Vector3f> rat_colours(const Individual& ind);
std::array<std::uint8_t, 3> bead_rgb(const std::string& colour);

FrameObservation observe(const Individual& ind, const Surface& surface, const std::vector<Camera>& cams,
                         const ObserveOptions& opt, std::mt19937_64& rng);

// Triangulated positions of the virtual points of `o`, with the beads' error (norm averaging noise_mm), drawn
// from `rng` (a stream of their own): one draw of three per point, seen or not, in order.
std::vector<Eigen::Vector3d> measure_virtual_points(const FrameObservation& o, double noise_mm, std::mt19937_64& rng);

}  // namespace ratbody::sim
