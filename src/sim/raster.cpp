#include "sim/raster.hpp"

#include <algorithm>
#include <cmath>

namespace ratbody::sim {

View render_view(const Camera& cam, const std::vector<Eigen::Vector3d>& v, const std::vector<std::array<int, 3>>& faces,
                 const std::vector<Eigen::Vector3f>* colour) {
  View out;
  out.width = cam.width;
  out.height = cam.height;
  const size_t npix = size_t(cam.width) * cam.height;
  out.depth.assign(npix, std::numeric_limits<float>::infinity());
  out.mask.assign(npix, 0);
  std::vector<float> shade;
  if (colour) {
    out.rgb.assign(npix * 3, 0);
    for (size_t i = 0; i < npix; ++i) out.rgb[3 * i] = out.rgb[3 * i + 1] = out.rgb[3 * i + 2] = 40;  // dark floor
  }
  std::vector<Eigen::Vector2d> px(v.size());
  std::vector<double> z(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    Eigen::Vector3d c = cam.to_camera(v[i]);
    z[i] = c.z();
    if (c.z() > 1.0) px[i] = cam.pixel(c);
  }
  Eigen::Vector3d eye = cam.centre();
  for (const auto& f : faces) {
    if (z[f[0]] <= 1.0 || z[f[1]] <= 1.0 || z[f[2]] <= 1.0) continue;  // behind the near plane
    const Eigen::Vector2d &a = px[f[0]], &b = px[f[1]], &c = px[f[2]];
    double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    int x0 = std::max(0, int(std::floor(std::min({a.x(), b.x(), c.x()})))),
        x1 = std::min(cam.width - 1, int(std::ceil(std::max({a.x(), b.x(), c.x()})))),
        y0 = std::max(0, int(std::floor(std::min({a.y(), b.y(), c.y()})))),
        y1 = std::min(cam.height - 1, int(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    if (x0 > x1 || y0 > y1) continue;
    double iz0 = 1 / z[f[0]], iz1 = 1 / z[f[1]], iz2 = 1 / z[f[2]];
    Eigen::Vector3f col = Eigen::Vector3f::Zero();
    float lambert = 0;
    if (colour) {
      // Flat shading, lit from the camera: brighter where the face looks at the camera.
      Eigen::Vector3d n = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]).normalized();
      Eigen::Vector3d to_eye = (eye - (v[f[0]] + v[f[1]] + v[f[2]]) / 3).normalized();
      lambert = 0.35f + 0.65f * float(std::abs(n.dot(to_eye)));
      col = ((*colour)[f[0]] + (*colour)[f[1]] + (*colour)[f[2]]) / 3;
    }
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        Eigen::Vector2d p(x, y);  // pixel centres at integer coordinates (OpenCV's convention)
        double w0 = ((b - p).x() * (c - p).y() - (b - p).y() * (c - p).x()) / area;
        double w1 = ((c - p).x() * (a - p).y() - (c - p).y() * (a - p).x()) / area;
        double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        float d = float(1 / (w0 * iz0 + w1 * iz1 + w2 * iz2));
        size_t i = size_t(y) * cam.width + x;
        if (d >= out.depth[i]) continue;
        out.depth[i] = d;
        out.mask[i] = 255;
        if (colour)
          for (int k = 0; k < 3; ++k) out.rgb[3 * i + k] = std::uint8_t(std::clamp(255.0f * lambert * col[k], 0.0f, 255.0f));
      }
  }
  return out;
}

void draw_bead(View& view, const Camera& cam, const Eigen::Vector3d& X, double radius_mm,
               const std::array<std::uint8_t, 3>& rgb, double tol_mm) {
  Eigen::Vector3d c = cam.to_camera(X);
  if (c.z() <= 1.0 || view.rgb.empty()) return;
  Eigen::Vector2d p = cam.pixel(c);
  double r = std::max(0.7, cam.fx * radius_mm / c.z());
  for (int y = int(std::floor(p.y() - r)); y <= int(std::ceil(p.y() + r)); ++y)
    for (int x = int(std::floor(p.x() - r)); x <= int(std::ceil(p.x() + r)); ++x) {
      if (x < 0 || y < 0 || x >= view.width || y >= view.height) continue;
      if ((Eigen::Vector2d(x, y) - p).norm() > r) continue;
      size_t i = size_t(y) * view.width + x;
      if (view.depth[i] < c.z() - radius_mm - tol_mm) continue;  // something is in front of the bead
      for (int k = 0; k < 3; ++k) view.rgb[3 * i + k] = rgb[k];
    }
}

}  // namespace ratbody::sim
