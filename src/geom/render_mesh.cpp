#include "ratbody/geom/render_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ratbody/error.hpp"
#include "ratbody/atomic_file.hpp"

namespace ratbody::geom {

Image render_mesh(const Mesh& mesh, const Eigen::MatrixXd& colors, const RenderView& view) {
  if (colors.rows() != mesh.num_vertices() || colors.cols() != 3) throw InputError("render_mesh: colors must be n×3");
  if (view.width < 8 || view.height < 8) throw InputError("render_mesh: image too small");
  const double pi = 3.14159265358979323846;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(view.pitch_deg * pi / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(view.yaw_deg * pi / 180, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  const Eigen::RowVector3d centre = 0.5 * (mesh.V.colwise().maxCoeff() + mesh.V.colwise().minCoeff());
  const Eigen::MatrixXd P = (mesh.V.rowwise() - centre) * R.transpose();  // x right, z up, y into the screen
  const double ext_x = P.col(0).cwiseAbs().maxCoeff(), ext_z = P.col(2).cwiseAbs().maxCoeff();
  const double scale = (1 - 2 * view.margin) * std::min(view.width / (2 * ext_x), view.height / (2 * ext_z));
  Image img{view.width, view.height, std::vector<std::uint8_t>(static_cast<size_t>(view.width) * view.height * 3, 255)};
  std::vector<double> depth(static_cast<size_t>(view.width) * view.height, std::numeric_limits<double>::infinity());
  auto sx = [&](int v) { return 0.5 * view.width + scale * P(v, 0); };
  auto sy = [&](int v) { return 0.5 * view.height - scale * P(v, 2); };
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    const Eigen::Vector3d pa = P.row(a).transpose(), pb = P.row(b).transpose(), pc = P.row(c).transpose();
    const Eigen::Vector3d n = (pb - pa).cross(pc - pa);
    if (n.norm() == 0) continue;
    const double shade = 0.35 + 0.65 * std::abs(n.normalized().y());  // light from the viewer, two-sided
    const double x[3] = {sx(a), sx(b), sx(c)}, y[3] = {sy(a), sy(b), sy(c)};
    const double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({x[0], x[1], x[2]})))),
              x1 = std::min(view.width - 1, static_cast<int>(std::ceil(std::max({x[0], x[1], x[2]})))),
              y0 = std::max(0, static_cast<int>(std::floor(std::min({y[0], y[1], y[2]})))),
              y1 = std::min(view.height - 1, static_cast<int>(std::ceil(std::max({y[0], y[1], y[2]}))));
    for (int py = y0; py <= y1; ++py)
      for (int px = x0; px <= x1; ++px) {
        const double qx = px + 0.5, qy = py + 0.5;
        const double w0 = ((x[1] - qx) * (y[2] - qy) - (x[2] - qx) * (y[1] - qy)) / area;
        const double w1 = ((x[2] - qx) * (y[0] - qy) - (x[0] - qx) * (y[2] - qy)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * P(a, 1) + w1 * P(b, 1) + w2 * P(c, 1);
        const size_t k = static_cast<size_t>(py) * view.width + px;
        if (z >= depth[k]) continue;
        depth[k] = z;
        for (int ch = 0; ch < 3; ++ch) {
          const double col = std::clamp(w0 * colors(a, ch) + w1 * colors(b, ch) + w2 * colors(c, ch), 0.0, 1.0);
          img.rgb[3 * k + ch] = static_cast<std::uint8_t>(std::lround(255 * col * shade));
        }
      }
  }
  return img;
}

Eigen::MatrixXd diverging_colors(const Eigen::VectorXd& f) {
  const double m = std::max(f.cwiseAbs().maxCoeff(), 1e-300);
  Eigen::MatrixXd c(f.size(), 3);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double t = std::clamp(f(i) / m, -1.0, 1.0);
    if (t >= 0)
      c.row(i) << 1.0, 1.0 - 0.85 * t, 1.0 - 0.85 * t;  // white → red
    else
      c.row(i) << 1.0 + 0.85 * t, 1.0 + 0.6 * t, 1.0;  // white → blue
  }
  return c;
}

void write_png(const std::string& path, const std::vector<Image>& panels) {
  if (panels.empty()) throw InputError("write_png: no panels");
  int width = 0;
  const int height = panels.front().height;
  for (const Image& p : panels) {
    if (p.height != height) throw InputError("write_png: panels differ in height");
    width += p.width;
  }
  cv::Mat out(height, width, CV_8UC3);
  int x0 = 0;
  for (const Image& p : panels) {
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < p.width; ++x) {
        const std::uint8_t* s = &p.rgb[(static_cast<size_t>(y) * p.width + x) * 3];
        out.at<cv::Vec3b>(y, x0 + x) = cv::Vec3b(s[2], s[1], s[0]);  // OpenCV is BGR
      }
    x0 += p.width;
  }
  write_file_atomically_via(path, [&](const std::string& tmp) { return cv::imwrite(tmp, out); });
}

}  // namespace ratbody::geom
