#include "ratbody/geom/camera_projection.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace ratbody::geom {

double monotonic_radius(const std::array<double, 5>& d) {
  const double k1 = d[0], k2 = d[1], k3 = d[4];
  if (k1 == 0 && k2 == 0 && k3 == 0) return std::numeric_limits<double>::infinity();
  // d/dr [r (1 + k1 r² + k2 r⁴ + k3 r⁶)] = 1 + 3 k1 r² + 5 k2 r⁴ + 7 k3 r⁶: the first r where it reaches 0.
  const double step = 1e-3, limit = 10.0;
  for (double r = step; r <= limit; r += step) {
    const double r2 = r * r;
    if (1 + 3 * k1 * r2 + 5 * k2 * r2 * r2 + 7 * k3 * r2 * r2 * r2 <= 0) return r - step;
  }
  return limit;
}

Projection project_points(const DistortedPinhole& c, const Eigen::MatrixXd& V, double near) {
  Projection p;
  const Eigen::Index n = V.rows();
  p.camera = (V * c.R.transpose()).rowwise() + c.t.transpose();
  p.pixels.setConstant(n, 2, std::numeric_limits<double>::quiet_NaN());
  p.usable.assign(static_cast<size_t>(n), false);
  const double r_max = monotonic_radius(c.distortion);
  const auto& d = c.distortion;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double z = p.camera(i, 2);
    if (!(z > near)) continue;
    const double x = p.camera(i, 0) / z, y = p.camera(i, 1) / z;
    const double r2 = x * x + y * y;
    if (!(r2 <= r_max * r_max)) continue;
    const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    p.pixels(i, 0) = c.fx * xd + c.skew * yd + c.cx;
    p.pixels(i, 1) = c.fy * yd + c.cy;
    p.usable[static_cast<size_t>(i)] = true;
  }
  return p;
}

DistortedPinhole look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, int width, int height, double fx,
                         double fy, double cx, double cy) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitY());
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // down on screen
  DistortedPinhole c;
  c.width = width, c.height = height, c.fx = fx, c.fy = fy, c.cx = cx, c.cy = cy;
  c.R.row(0) = x.transpose(), c.R.row(1) = y.transpose(), c.R.row(2) = z.transpose();
  c.t = -c.R * eye;
  return c;
}

}  // namespace ratbody::geom
