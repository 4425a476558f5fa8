// Closest points on a triangle mesh (CGAL AABB tree behind a small interface; CGAL stays out of headers).
#pragma once
#include <memory>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

// Barycentric coordinates of the point of triangle (a, b, c) nearest to p (clamped to the triangle; a
// degenerate triangle gives the nearest point on its longest edge).
Eigen::Vector3d closest_point_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);

struct ClosestPoint {
  SurfacePoint where;        // face and barycentric coordinates
  Eigen::Vector3d position;  // the closest point itself
  double distance = 0.0;
};

// Build once per mesh pose, query many points. The tree copies the mesh.
class ClosestPointTree {
 public:
  explicit ClosestPointTree(const Mesh& mesh);
  ~ClosestPointTree();
  ClosestPointTree(ClosestPointTree&&) noexcept;
  ClosestPointTree& operator=(ClosestPointTree&&) noexcept;

  ClosestPoint query(const Eigen::Vector3d& p) const;
  std::vector<ClosestPoint> query(const Eigen::MatrixXd& points) const;  // points: k×3

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratbody::geom
