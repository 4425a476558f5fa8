// The small bound scene of the GaussianRat tests (tests/test_splat_train.cpp, test_splat_chain.cpp): a bumpy 6×6
// grid (50 faces, 40 mm across), its bent second pose, "true" Gaussians coloured by face, and cameras looking at
// the grid's centre.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "ratbody/splat/binding.hpp"
#include "ratbody/splat/rasterize.hpp"

namespace ratbody::test {

// A camera at C looking at the origin, OpenCV axes (x right, y down, z forward).
inline splat::PinholeCamera look_at_origin(const Eigen::Vector3d& C, int w, int h, double f) {
  const Eigen::Vector3d z = (-C).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1));
  if (x.norm() < 1e-6) x = Eigen::Vector3d(1, 0, 0);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose(), R.row(1) = y.transpose(), R.row(2) = z.transpose();
  const Eigen::Vector3d t = -R * C;
  splat::PinholeCamera c;
  c.width = w, c.height = h, c.fx = c.fy = f, c.cx = 0.5 * w - 0.5, c.cy = 0.5 * h - 0.5, c.near = 10;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c.R[3 * i + j] = R(i, j);
  for (int i = 0; i < 3; ++i) c.t[i] = t[i];
  return c;
}

struct GridMesh {
  Eigen::MatrixXd V, V_bent;  // 36 vertices, mm
  Eigen::MatrixXi F;          // 50 faces
};

inline GridMesh grid_mesh() {
  GridMesh g;
  const int n = 6;
  g.V.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) g.V.row(j * n + i) << 8.0 * i - 20, 8.0 * j - 20, 3 * std::sin(0.9 * i) * std::cos(0.7 * j);
  g.F.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      g.F.row(f++) << a, b, d;
      g.F.row(f++) << a, d, c;
    }
  g.V_bent = g.V;
  for (int v = 0; v < g.V_bent.rows(); ++v) g.V_bent(v, 2) += 0.05 * g.V_bent(v, 0) * g.V_bent(v, 0) / 8;
  return g;
}

// Two Gaussians per face, opaque (α 0.9), colours that change from face to face; pose features of dimension 2.
inline splat::BoundGaussians grid_truth(const Eigen::MatrixXi& F) {
  splat::BindingInit ti;
  ti.per_face = 2, ti.opacity = 0.9, ti.scale_in_plane = 0.7, ti.scale_normal = 0.2, ti.seed = 5;
  splat::BoundGaussians g = splat::init_binding(static_cast<int>(F.rows()), 2, ti);
  for (int i = 0; i < g.size(); ++i) {
    const int fc = g.face[i];
    g.colour.row(i) << 0.2 + 0.6 * ((fc / 2) % 5) / 4.0, 0.8 - 0.6 * ((fc / 10) % 5) / 4.0, (fc % 2) ? 0.9 : 0.1;
  }
  return g;
}

}  // namespace ratbody::test
