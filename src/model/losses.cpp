#include "ratbody/model/losses.hpp"

#include <filesystem>

namespace ratbody::model {

double marker_loss(const PreparedFrame& f, const Eigen::MatrixXd& x, Eigen::MatrixXd* grad) {
  const Eigen::Index N = x.rows();
  if (grad) grad->setZero(N, 3);
  const int n = f.targets();
  if (n == 0) return 0;
  double sum = 0;
  for (Eigen::Index j = 0; j < N; ++j) {
    if (!f.target_mask[j]) continue;
    const Eigen::RowVector3d r = x.row(j) - f.target.row(j);
    const double d = r.norm();
    sum += d;
    if (grad && d > 0) grad->row(j) = r / (d * n);
  }
  return sum / n;
}

std::vector<SilhouetteView> frame_silhouettes(const std::string& dir, const data::Calibration& calibration,
                                              const std::string& session, int frame) {
  std::vector<SilhouetteView> views;
  for (const auto& cam : calibration.cameras) {
    const std::string path = data::frame_image_path(dir, "masks", session, cam.name, frame);
    if (!std::filesystem::exists(path)) continue;
    views.push_back(SilhouetteView::from_png(PinholeCamera::from_calibration(cam), path));
  }
  return views;
}

}  // namespace ratbody::model
