// What linear blend skinning lacks, added on top of the skinned surface so it is not a linear function of the
// bones: trunk girth that bulges where the spine flexes (rounds beyond its rest bend) and thins where it
// stretches (straightens or hollows), breathing (a slow radial swell of the thorax), and fur-scale noise (a seeded, smooth field of
// sub-millimetre normal displacements that drifts slowly in time).
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "sim/rig.hpp"

namespace ratbody::sim {

struct ShapeModel {
  std::vector<int> spine;              // skeleton bodies from pelvis to the neck
  std::vector<double> rest_bend;       // rest sagittal bend at each spine node (radians)
  std::vector<int> spine_of_vertex;    // nearest spine node of each vertex
  std::vector<double> trunk_weight;    // [0,1]: how much a vertex follows the trunk's girth
  std::vector<double> breath_weight;   // [0,1]: thorax vertices swell with breathing
  double girth = 1.0;                  // this individual's girth relative to the model
  double flex_gain = 0.35;             // relative girth change per radian of bend beyond rest
  double breath_amplitude = 0.018, breath_hz = 1.6, breath_phase = 0;
  double fur_mm = 0.3;
  struct Wave {
    Eigen::Vector3d k;  // spatial frequency (rad / length unit)
    double omega, phase;
  };
  std::vector<Wave> fur_waves;
  std::vector<Eigen::Vector3d> rest_vertices;  // where the fur field is sampled
};

// `length_unit_mm`: millimetres per rig length unit (so wavelengths and amplitudes are physical).
ShapeModel make_shape(const Rig& rig, double girth, double length_unit_mm, std::uint64_t seed);

// Apply girth, breathing and fur to skinned vertices in place, at time t (seconds).
void deform(const ShapeModel& shape, const std::vector<Eigen::Isometry3d>& body_world, double t,
            const std::vector<std::array<int, 3>>& faces, std::vector<Eigen::Vector3d>& vertices);

std::vector<Eigen::Vector3d> vertex_normals(const std::vector<Eigen::Vector3d>& v,
                                            const std::vector<std::array<int, 3>>& faces);

}  // namespace ratbody::sim
