// The kinematic skeleton that poses the skin: a body tree with rest transforms, hinge joints and sites, and its
// forward kinematics (MuJoCo's: a joint turns its body about the joint's anchor, joints in declaration order).
#pragma once
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/mjcf.hpp"
#include "sim/skin.hpp"

namespace ratbody::sim {

struct Skeleton {
  struct Body {
    std::string name;
    int parent = -1;
    Eigen::Vector3d pos;     // rest translation relative to the parent (the world for the root)
    Eigen::Quaterniond quat; // rest rotation relative to the parent
  };
  struct Joint {
    std::string name, cls;
    int body = -1;
    Eigen::Vector3d anchor, axis;  // body frame
    bool slide = false;
    double lo = 0, hi = 0;  // range; lo == hi == 0 and !limited means free
    bool limited = false;
  };
  struct Site {
    std::string name;
    int body = -1;
    Eigen::Vector3d pos;
  };
  std::vector<Body> bodies;  // parents before children
  std::vector<Joint> joints;
  std::vector<Site> sites;
  int body(const std::string& name) const;
  int joint(const std::string& name) const;
  int site(const std::string& name) const;
  Skeleton scaled(double s) const;  // all lengths times s (rotations unchanged)
};

// The XML's own skeleton, lengths times `scale`.
Skeleton skeleton_from_xml(const MjModel& model, double scale = 1.0);

// A skeleton that agrees with the skin: each body's rest transform relative to its parent is
// inverse(parent bind) * (child bind), so at rest every body sits at its bind pose. Joint anchors and sites are
// the XML's times the uniform scale that best maps XML rest body positions onto the bind positions (returned in
// *fitted_scale; ~1.217 for the dm_control rodent). Every body of the model needs a bone.
Skeleton skeleton_from_skin(const MjModel& model, const WeldedSkin& skin, double* fitted_scale = nullptr);

// Joint values (radians / lengths), one per skeleton joint, and where the root body goes.
struct Pose {
  Eigen::Isometry3d root = Eigen::Isometry3d::Identity();  // applied on top of the root's rest transform
  std::vector<double> q;
};

// World transform of every body.
std::vector<Eigen::Isometry3d> forward_kinematics(const Skeleton& skel, const Pose& pose);
Eigen::Vector3d site_position(const Skeleton& skel, const std::vector<Eigen::Isometry3d>& bodies, int site);

}  // namespace ratbody::sim
