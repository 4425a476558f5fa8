#include "ratbody/model/silhouette_loss.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ratbody/error.hpp"

namespace ratbody::model {

PinholeCamera PinholeCamera::from_calibration(const data::CameraCalibration& c) {
  PinholeCamera p;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.K(i, j) = c.matrix[i][j];
  p.k1 = c.distortions[0], p.k2 = c.distortions[1], p.p1 = c.distortions[2], p.p2 = c.distortions[3];
  p.k3 = c.distortions[4];
  const Eigen::Vector3d r(c.rotation[0], c.rotation[1], c.rotation[2]);
  p.R = r.norm() > 0 ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  p.t = Eigen::Vector3d(c.translation[0], c.translation[1], c.translation[2]);
  p.width = c.width, p.height = c.height;
  return p;
}

bool PinholeCamera::project(const Eigen::Vector3d& X, Eigen::Vector2d& uv, Eigen::Matrix<double, 2, 3>* J) const {
  const Eigen::Vector3d xc = R * X + t;
  if (xc.z() <= 1.0) return false;
  const double x = xc.x() / xc.z(), y = xc.y() / xc.z(), r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  uv = Eigen::Vector2d(K(0, 0) * xd + K(0, 1) * yd + K(0, 2), K(1, 1) * yd + K(1, 2));
  if (J) {
    const double dradial = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // ∂radial/∂(r²)
    Eigen::Matrix2d Dd;  // ∂(xd, yd)/∂(x, y)
    Dd(0, 0) = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
    Dd(0, 1) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    Dd(1, 0) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    Dd(1, 1) = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
    Eigen::Matrix<double, 2, 3> Dp;  // ∂(x, y)/∂x_c
    Dp << 1 / xc.z(), 0, -x / xc.z(), 0, 1 / xc.z(), -y / xc.z();
    Eigen::Matrix2d Kd;
    Kd << K(0, 0), K(0, 1), 0, K(1, 1);
    *J = Kd * Dd * Dp * R;
  }
  return true;
}

SilhouetteView SilhouetteView::from_mask(const PinholeCamera& camera, const std::vector<unsigned char>& mask) {
  if (mask.size() != size_t(camera.width) * camera.height)
    throw InputError("silhouette: mask has " + std::to_string(mask.size()) + " pixels, the camera " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  // distanceTransform measures from every non-zero pixel to the nearest zero one: zeros on the rat.
  cv::Mat outside(camera.height, camera.width, CV_8U);
  for (size_t i = 0; i < mask.size(); ++i) outside.data[i] = mask[i] ? 0 : 255;
  cv::Mat dist;
  cv::distanceTransform(outside, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  SilhouetteView v;
  v.camera = camera;
  v.distance.assign(dist.ptr<float>(0), dist.ptr<float>(0) + mask.size());
  return v;
}

SilhouetteView SilhouetteView::from_png(const PinholeCamera& camera, const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw InputError(path + ": cannot read the mask (missing or not an image)");
  if (m.cols != camera.width || m.rows != camera.height)
    throw InputError(path + ": mask is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + ", the camera " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  std::vector<unsigned char> mask(m.data, m.data + m.total());
  return from_mask(camera, mask);
}

double SilhouetteView::sample(const Eigen::Vector2d& uv, Eigen::Vector2d* grad) const {
  const int W = camera.width, H = camera.height;
  const Eigen::Vector2d c(std::clamp(uv.x(), 0.0, W - 1.0), std::clamp(uv.y(), 0.0, H - 1.0));
  const int x0 = std::min(static_cast<int>(c.x()), W - 2), y0 = std::min(static_cast<int>(c.y()), H - 2);
  const double fx = c.x() - x0, fy = c.y() - y0;
  auto D = [&](int x, int y) { return double(distance[size_t(y) * W + x]); };
  const double d00 = D(x0, y0), d10 = D(x0 + 1, y0), d01 = D(x0, y0 + 1), d11 = D(x0 + 1, y0 + 1);
  double value = (1 - fy) * ((1 - fx) * d00 + fx * d10) + fy * ((1 - fx) * d01 + fx * d11);
  Eigen::Vector2d g((1 - fy) * (d10 - d00) + fy * (d11 - d01), (1 - fx) * (d01 - d00) + fx * (d11 - d10));
  // Beyond the border: the distance outside adds to the border's value, its gradient points outwards.
  const Eigen::Vector2d out = uv - c;
  const double beyond = out.norm();
  if (beyond > 0) {
    value += beyond;
    g = out / beyond;  // the clamped coordinate does not move with uv along the clamped axes
    if (out.x() == 0) g.x() = (1 - fy) * (d10 - d00) + fy * (d11 - d01);
    if (out.y() == 0) g.y() = (1 - fx) * (d01 - d00) + fx * (d11 - d10);
  }
  if (grad) *grad = g;
  return value;
}

double silhouette_loss(const std::vector<SilhouetteView>& views, const Eigen::MatrixXd& X, Eigen::MatrixXd* grad) {
  if (X.cols() != 3) throw InputError("silhouette: points must be N x 3");
  if (grad) grad->setZero(X.rows(), 3);
  double sum = 0;
  long count = 0;
  for (const auto& v : views) {
    for (Eigen::Index j = 0; j < X.rows(); ++j) {
      Eigen::Vector2d uv, g;
      Eigen::Matrix<double, 2, 3> J;
      if (!v.camera.project(X.row(j).transpose(), uv, grad ? &J : nullptr)) continue;
      sum += v.sample(uv, grad ? &g : nullptr);
      ++count;
      if (grad) grad->row(j) += (J.transpose() * g).transpose();
    }
  }
  if (count == 0) return 0;
  if (grad) *grad /= double(count);
  return sum / count;
}

}  // namespace ratbody::model
