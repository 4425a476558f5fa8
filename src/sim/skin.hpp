// MuJoCo's binary skin (.skn): bind-pose vertices, triangles and per-bone vertex weights, and the welding of
// the vertices that the file duplicates along UV seams into one closed surface.
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ratbody::sim {

struct SkinBone {
  std::string body;  // the MJCF body this bone follows
  Eigen::Vector3d bind_pos;
  Eigen::Quaterniond bind_quat;  // the body's pose at bind time
  std::vector<int> vertex;
  std::vector<float> weight;
};

struct Skin {
  std::vector<Eigen::Vector3d> vertices;  // bind pose, file units (metres)
  std::vector<float> texcoords;
  std::vector<std::array<int, 3>> faces;
  std::vector<SkinBone> bones;
};

// Little-endian layout documented in ../shared/README.md. Throws InputError naming `source` and the byte offset.
Skin read_skn(std::span<const std::uint8_t> bytes, const std::string& source);

// Seam duplicates merged: one vertex per distinct bind position.
struct WeldedSkin {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> faces;  // over the welded vertices
  std::vector<int> welded_of;             // original vertex -> welded vertex
  // Per welded vertex, its (bone, weight) pairs; weights sum to 1.
  std::vector<std::vector<std::pair<int, double>>> weights;
  std::vector<Eigen::Vector3d> bind_pos;
  std::vector<Eigen::Quaterniond> bind_quat;
  std::vector<std::string> bone_body;
};
WeldedSkin weld(const Skin& skin);

}  // namespace ratbody::sim
