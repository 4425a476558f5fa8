#include "sim/dome.hpp"

#include <cmath>
#include <cstdio>

namespace ratbody::sim {

namespace {
struct Solid {
  double R, h, hp;  // pentagon circumradius, antiprism height, pyramid height
};
Solid solid(double a) {
  double R = a / (2 * std::sin(M_PI / 5));
  double chord = 2 * R * std::sin(M_PI / 10);  // between a bottom vertex and the top vertex 36 degrees round
  return {R, std::sqrt(a * a - chord * chord), std::sqrt(a * a - R * R)};
}
}  // namespace

std::vector<DomeFace> ratdome_faces(double a) {
  Solid s = solid(a);
  auto bottom = [&](int k) {
    double phi = 2 * M_PI * k / 5;
    return Eigen::Vector3d(s.R * std::cos(phi), s.R * std::sin(phi), 0);
  };
  auto top = [&](int k) {
    double phi = 2 * M_PI * k / 5 + M_PI / 5;
    return Eigen::Vector3d(s.R * std::cos(phi), s.R * std::sin(phi), s.h);
  };
  Eigen::Vector3d apex(0, 0, s.h + s.hp);
  std::vector<DomeFace> f;
  auto add = [&](Eigen::Vector3d a0, Eigen::Vector3d a1, Eigen::Vector3d a2) {
    f.push_back({{a0, a1, a2}, (a0 + a1 + a2) / 3});
  };
  for (int k = 0; k < 5; ++k) add(bottom(k), bottom(k + 1), top(k));      // lower ring: base on the floor
  for (int k = 0; k < 5; ++k) add(top(k), top(k + 1), bottom(k + 1));     // upper ring: apex down
  for (int k = 0; k < 5; ++k) add(top(k), top(k + 1), apex);              // the pyramid
  return f;
}

Eigen::Vector3d ratdome_centre(double a) { return {0, 0, solid(a).h / 2}; }

Eigen::Vector2d Camera::pixel(const Eigen::Vector3d& xc) const {
  double x = xc.x() / xc.z(), y = xc.y() / xc.z();
  double r2 = x * x + y * y;
  double radial = 1 + dist[0] * r2 + dist[1] * r2 * r2 + dist[4] * r2 * r2 * r2;
  double xd = x * radial + 2 * dist[2] * x * y + dist[3] * (r2 + 2 * x * x);
  double yd = y * radial + dist[2] * (r2 + 2 * y * y) + 2 * dist[3] * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

bool Camera::project(const Eigen::Vector3d& X, Eigen::Vector2d& px) const {
  Eigen::Vector3d xc = to_camera(X);
  if (xc.z() <= 1e-6) return false;
  px = pixel(xc);
  return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < width - 0.5 && px.y() < height - 0.5;
}

std::vector<Camera> ratdome_cameras(int width, int height, double a) {
  Eigen::Vector3d target = ratdome_centre(a);
  std::vector<Camera> cams;
  int k = 0;
  for (const auto& face : ratdome_faces(a)) {
    Camera c;
    char name[16];
    std::snprintf(name, sizeof name, "cam%02d", k++);
    c.name = name;
    c.width = width;
    c.height = height;
    c.fx = c.fy = (width / 2.0) / std::tan(50.0 * M_PI / 180.0);
    c.cx = (width - 1) / 2.0;
    c.cy = (height - 1) / 2.0;
    c.dist = {-0.12, 0.02, 0, 0, 0};
    Eigen::Vector3d z = (target - face.centre).normalized();
    Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());  // image right; image down is then world down-ish
    if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
    x.normalize();
    Eigen::Vector3d y = z.cross(x);
    c.R.row(0) = x;
    c.R.row(1) = y;
    c.R.row(2) = z;
    c.t = -c.R * face.centre;
    cams.push_back(c);
  }
  return cams;
}

data::Calibration to_calibration(const std::vector<Camera>& cams) {
  data::Calibration cal;
  for (const auto& c : cams) {
    data::CameraCalibration cc;
    cc.name = c.name;
    cc.width = c.width;
    cc.height = c.height;
    cc.matrix = {{{c.fx, 0, c.cx}, {0, c.fy, c.cy}, {0, 0, 1}}};
    cc.distortions = c.dist;
    Eigen::AngleAxisd aa(c.R);
    Eigen::Vector3d r = aa.axis() * aa.angle();
    cc.rotation = {r.x(), r.y(), r.z()};
    cc.translation = {c.t.x(), c.t.y(), c.t.z()};
    cal.cameras.push_back(cc);
  }
  cal.metadata["adjusted"] = "false";
  cal.metadata["error"] = "0.0";
  return cal;
}

std::vector<Camera> from_calibration(const data::Calibration& cal) {
  std::vector<Camera> out;
  for (const auto& cc : cal.cameras) {
    Camera c;
    c.name = cc.name;
    c.width = cc.width;
    c.height = cc.height;
    c.fx = cc.matrix[0][0];
    c.fy = cc.matrix[1][1];
    c.cx = cc.matrix[0][2];
    c.cy = cc.matrix[1][2];
    c.dist = cc.distortions;
    Eigen::Vector3d r(cc.rotation[0], cc.rotation[1], cc.rotation[2]);
    c.R = r.norm() > 0 ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    c.t = {cc.translation[0], cc.translation[1], cc.translation[2]};
    out.push_back(c);
  }
  return out;
}

}  // namespace ratbody::sim
