// A MuJoCo MJCF reader for what ratbody needs of a body model: the body tree, hinge/slide joints (axis, anchor,
// range, with <default class> inheritance and childclass), and sites. Lengths stay in the file's units.
#pragma once
#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

namespace ratbody::sim {

struct MjJoint {
  std::string name, cls, type = "hinge";
  int body = -1;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();   // anchor in the body frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the body frame
  bool limited = false;
  double range[2] = {0, 0};  // radians for hinges
};

struct MjSite {
  std::string name;
  int body = -1;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
};

struct MjBody {
  std::string name;
  int parent = -1;  // -1: child of the world; parents come before children
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
  std::vector<int> joints, sites;
};

struct MjModel {
  std::string name;
  std::vector<MjBody> bodies;
  std::vector<MjJoint> joints;
  std::vector<MjSite> sites;
  int body(std::string_view name) const;   // -1 when absent
  int joint(std::string_view name) const;
  int site(std::string_view name) const;
};

// Throws InputError naming `source` and the line for malformed XML, unknown classes, bad numbers.
MjModel parse_mjcf(std::string_view xml, const std::string& source);

}  // namespace ratbody::sim
