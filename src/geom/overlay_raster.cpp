#include "ratbody/geom/overlay_raster.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "ratbody/error.hpp"

namespace ratbody::geom {

size_t SurfaceLayer::covered_pixels() const {
  return static_cast<size_t>(std::count_if(face.begin(), face.end(), [](int f) { return f >= 0; }));
}

SurfaceLayer rasterize_projected(const Projection& p, const Eigen::MatrixXi& F, int width, int height) {
  if (width <= 0 || height <= 0) throw InputError("rasterize_projected: the image size must be positive");
  if (p.camera.rows() != p.pixels.rows() || static_cast<size_t>(p.pixels.rows()) != p.usable.size())
    throw InputError("rasterize_projected: the projection's arrays differ in length");
  const size_t npix = static_cast<size_t>(width) * height;
  SurfaceLayer L{width, height, std::vector<float>(npix, std::numeric_limits<float>::infinity()), std::vector<float>(npix, 0.0f),
                 std::vector<int>(npix, -1)};
  const Eigen::Index n = p.pixels.rows();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int i0 = F(f, 0), i1 = F(f, 1), i2 = F(f, 2);
    if (i0 < 0 || i1 < 0 || i2 < 0 || i0 >= n || i1 >= n || i2 >= n)
      throw InputError("rasterize_projected: face " + std::to_string(f) + " indexes a point that is not there");
    if (!p.usable[size_t(i0)] || !p.usable[size_t(i1)] || !p.usable[size_t(i2)]) continue;
    const double ax = p.pixels(i0, 0), ay = p.pixels(i0, 1), bx = p.pixels(i1, 0), by = p.pixels(i1, 1), cx = p.pixels(i2, 0),
                 cy = p.pixels(i2, 1);
    const double area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, int(std::ceil(std::min({ax, bx, cx})))), x1 = std::min(width - 1, int(std::floor(std::max({ax, bx, cx}))));
    const int y0 = std::max(0, int(std::ceil(std::min({ay, by, cy})))), y1 = std::min(height - 1, int(std::floor(std::max({ay, by, cy}))));
    if (x0 > x1 || y0 > y1) continue;
    // Shading by the normal, two-sided: how squarely the face looks at the camera (the eye is the origin).
    const Eigen::Vector3d A = p.camera.row(i0), B = p.camera.row(i1), C = p.camera.row(i2);
    const Eigen::Vector3d normal = (B - A).cross(C - A);
    const Eigen::Vector3d centre = (A + B + C) / 3;
    if (normal.norm() == 0 || centre.norm() == 0) continue;
    const float facing = float(std::abs(normal.normalized().dot(centre.normalized())));
    const double iz0 = 1 / A.z(), iz1 = 1 / B.z(), iz2 = 1 / C.z();
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double w0 = ((bx - x) * (cy - y) - (by - y) * (cx - x)) / area;
        const double w1 = ((cx - x) * (ay - y) - (cy - y) * (ax - x)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = float(1 / (w0 * iz0 + w1 * iz1 + w2 * iz2));
        const size_t k = size_t(y) * width + x;
        if (z >= L.depth[k]) continue;
        L.depth[k] = z;
        L.facing[k] = facing;
        L.face[k] = int(f);
      }
  }
  return L;
}

}  // namespace ratbody::geom
