// One simulated rat: age sets its size (nose-to-tail-base length) and girth, with per-individual variation;
// its bead markers sit at fixed barycentric places on faces of its skin; its keypoints are skin vertices at
// anatomical places. Lengths in mm.
#pragma once
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/rig.hpp"
#include "sim/shape.hpp"

namespace ratbody::sim {

struct Marker {
  std::string id;      // unique within the individual
  int face = -1;       // welded-skin face
  Eigen::Vector3d bary;
  std::string colour;  // red | black | orange | blue
};

struct Individual {
  std::string name;  // e.g. "rat_7w"
  int age_weeks = 0;
  double length_mm = 0;  // nose to tail base at rest
  double girth = 1.0;
  std::uint64_t seed = 0;
  Rig rig;  // scaled to mm
  ShapeModel shape;
  std::vector<Marker> markers;
};

// Nose-to-tail-base length of a rat of this age (about 140 mm at 5 weeks to about 240 mm at 14 weeks).
double nose_to_tail_base_mm(double age_weeks);

// The paper's marker counts: 58 (7 w), 33 (9 w), 66 (11 w); none otherwise.
int paper_marker_count(int age_weeks);

Individual make_individual(int age_weeks, int n_markers, std::uint64_t seed);

// The 10 keypoints and the welded-skin vertex of each (the same on every individual).
const std::vector<std::string>& keypoint_names();
const std::vector<int>& keypoint_vertices();

// Which welded-skin vertices are tail (over half their skinning weight on caudal vertebrae): the tail may curl
// to fit the tube, and it cannot hold the rat up.
std::vector<char> tail_vertices(const Individual& ind);

// Rest-pose nose-to-tail-base length of the unscaled model (rig units).
double model_nose_to_tail_base();

// A posed surface: skinned, then girth/breathing/fur.
struct Surface {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Isometry3d> bodies;
};
Surface pose_surface(const Individual& ind, const Pose& pose, double t_seconds);

Eigen::Vector3d marker_position(const Individual& ind, const Marker& m, const std::vector<Eigen::Vector3d>& v);
// Outward unit normal of a marker's face.
Eigen::Vector3d marker_normal(const Marker& m, const Individual& ind, const std::vector<Eigen::Vector3d>& v);

}  // namespace ratbody::sim
