#include "ratbody/model/contour_loss.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace ratbody::model {

InsideDistance InsideDistance::from_view(const SilhouetteView& view) {
  const int W = view.camera.width, H = view.camera.height;
  int xmin = W, ymin = H, xmax = -1, ymax = -1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (view.distance[size_t(y) * W + x] == 0.0f) xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  InsideDistance out;
  if (xmax < 0) return out;  // an empty mask: nothing is inside
  out.x0 = std::max(0, xmin - 1), out.y0 = std::max(0, ymin - 1);
  out.width = std::min(W - 1, xmax + 1) - out.x0 + 1, out.height = std::min(H - 1, ymax + 1) - out.y0 + 1;
  // distanceTransform measures from every non-zero pixel to the nearest zero one: here non-zero on the rat.
  cv::Mat on(out.height, out.width, CV_8U);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      on.at<unsigned char>(y, x) = view.distance[size_t(y + out.y0) * W + (x + out.x0)] == 0.0f ? 255 : 0;
  cv::Mat dist;
  cv::distanceTransform(on, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  out.values.assign(dist.ptr<float>(0), dist.ptr<float>(0) + size_t(out.width) * out.height);
  return out;
}

double InsideDistance::sample(const Eigen::Vector2d& uv, Eigen::Vector2d* grad) const {
  if (grad) grad->setZero();
  const double u = uv.x() - x0, v = uv.y() - y0;
  if (width < 2 || height < 2 || !(u >= 0 && v >= 0 && u <= width - 1 && v <= height - 1)) return 0;
  const int xi = std::min(int(u), width - 2), yi = std::min(int(v), height - 2);
  const double fx = u - xi, fy = v - yi;
  auto I = [&](int x, int y) { return double(values[size_t(y) * width + x]); };
  const double i00 = I(xi, yi), i10 = I(xi + 1, yi), i01 = I(xi, yi + 1), i11 = I(xi + 1, yi + 1);
  if (grad) *grad = Eigen::Vector2d((1 - fy) * (i10 - i00) + fy * (i11 - i01), (1 - fx) * (i01 - i00) + fx * (i11 - i10));
  return (1 - fy) * ((1 - fx) * i00 + fx * i10) + fy * ((1 - fx) * i01 + fx * i11);
}

std::vector<ContourPair> contour_pairs(const std::vector<SilhouetteView>& views, const Eigen::MatrixXd& X,
                                       const Eigen::MatrixXd& normals, double max_cos) {
  std::vector<ContourPair> pairs;
  for (size_t v = 0; v < views.size(); ++v) {
    const PinholeCamera& c = views[v].camera;
    const Eigen::Vector3d centre = -c.R.transpose() * c.t;
    for (Eigen::Index j = 0; j < X.rows(); ++j) {
      Eigen::Vector2d uv;
      if (!c.project(X.row(j).transpose(), uv)) continue;
      const Eigen::Vector3d ray = (X.row(j).transpose() - centre).normalized();
      if (std::abs(normals.row(j).dot(ray)) < max_cos) pairs.push_back({int(j), int(v)});
    }
  }
  return pairs;
}

double contour_loss(const std::vector<SilhouetteView>& views, const std::vector<InsideDistance>& inside,
                    const std::vector<ContourPair>& pairs, const Eigen::MatrixXd& X, double tau, Eigen::MatrixXd* grad) {
  if (grad) grad->setZero(X.rows(), 3);
  double sum = 0;
  long count = 0;
  for (const auto& p : pairs) {
    const SilhouetteView& view = views[p.view];
    Eigen::Vector2d uv, gd, gi;
    Eigen::Matrix<double, 2, 3> J;
    if (!view.camera.project(X.row(p.point).transpose(), uv, grad ? &J : nullptr)) continue;
    ++count;
    const double d = view.sample(uv, &gd) + inside[p.view].sample(uv, &gi) - 1;
    if (d <= 0) continue;  // on the boundary's pixels
    if (d >= tau) {
      sum += tau * tau;  // too far inside or out to be this point's contour: no pull
      continue;
    }
    sum += d * d;
    if (grad) grad->row(p.point) += (2 * d * J.transpose() * (gd + gi)).transpose();
  }
  if (count == 0) return 0;
  if (grad) *grad /= double(count);
  return sum / count;
}

}  // namespace ratbody::model
