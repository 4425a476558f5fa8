// The one file that includes CGAL's AABB tree (its headers compile slowly).
#include "ratbody/geom/closest_point.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "ratbody/error.hpp"

namespace ratbody::geom {

// Nearest point of triangle (a, b, c) to p as barycentric coordinates: Ericson, Real-Time Collision
// Detection §5.1.5 (Voronoi regions of the vertices, then the edges, then the face).
Eigen::Vector3d closest_point_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0 && (d4 - d3) + (d5 - d6) > 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = va + vb + vc;
  if (!(denom > 0)) {  // degenerate triangle: best of the three edges
    Eigen::Vector3d best(1, 0, 0);
    double best_d = (p - a).squaredNorm();
    const Eigen::Vector3d q[3] = {a, b, c};
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d s = q[e], t = q[(e + 1) % 3];
      const double len2 = (t - s).squaredNorm();
      const double u = len2 > 0 ? std::clamp((p - s).dot(t - s) / len2, 0.0, 1.0) : 0.0;
      const double d = (s + u * (t - s) - p).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best.setZero();
        best(e) = 1 - u;
        best((e + 1) % 3) = u;
      }
    }
    return best;
  }
  const double v = vb / denom, w = vc / denom;
  return {1 - v - w, v, w};
}

namespace {
using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Point = K::Point_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
}  // namespace

struct ClosestPointTree::Impl {
  Mesh mesh;
  std::vector<Triangle> triangles;
  Tree tree;
};

ClosestPointTree::ClosestPointTree(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.num_faces() == 0) throw InputError("closest point: the mesh has no faces");
  impl_->mesh = mesh;
  impl_->triangles.reserve(mesh.num_faces());
  auto pt = [&](int v) { return Point(mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2)); };
  for (int f = 0; f < mesh.num_faces(); ++f)
    impl_->triangles.emplace_back(pt(mesh.F(f, 0)), pt(mesh.F(f, 1)), pt(mesh.F(f, 2)));
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.accelerate_distance_queries();
}

ClosestPointTree::~ClosestPointTree() = default;
ClosestPointTree::ClosestPointTree(ClosestPointTree&&) noexcept = default;
ClosestPointTree& ClosestPointTree::operator=(ClosestPointTree&&) noexcept = default;

ClosestPoint ClosestPointTree::query(const Eigen::Vector3d& p) const {
  const auto [point, primitive] = impl_->tree.closest_point_and_primitive(Point(p.x(), p.y(), p.z()));
  (void)point;
  ClosestPoint out;
  out.where.face = static_cast<int>(primitive - impl_->triangles.cbegin());
  const Mesh& m = impl_->mesh;
  const Eigen::Vector3i f = m.F.row(out.where.face);
  out.where.bary = closest_point_barycentric(p, m.V.row(f(0)), m.V.row(f(1)), m.V.row(f(2)));
  out.position = surface_point_position(m.V, m.F, out.where);
  out.distance = (out.position - p).norm();
  return out;
}

std::vector<ClosestPoint> ClosestPointTree::query(const Eigen::MatrixXd& points) const {
  std::vector<ClosestPoint> out;
  out.reserve(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) out.push_back(query(Eigen::Vector3d(points.row(i).transpose())));
  return out;
}

}  // namespace ratbody::geom
