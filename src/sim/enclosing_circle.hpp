// The smallest circle enclosing a set of 2D points (Welzl's algorithm, iterative, on a fixed-seed shuffle:
// expected linear time, deterministic). The behaviour uses it to find the least shift that fits a pose into
// the tube: a pose fits iff its enclosing circle's radius is within the tube's.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace ratbody::sim {

struct Circle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0;
};

Circle enclosing_circle(std::vector<Eigen::Vector2d> points);

}  // namespace ratbody::sim
