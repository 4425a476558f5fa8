#include "ratbody/geom/umeyama.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <string>

#include "ratbody/error.hpp"

namespace ratbody::geom {

Eigen::MatrixXd Similarity::apply(const Eigen::MatrixXd& points) const {
  return ((scale * rotation * points.transpose()).colwise() + translation).transpose();
}

Similarity umeyama_similarity(const Eigen::MatrixXd& src, const Eigen::MatrixXd& dst, bool with_scale) {
  if (src.cols() != 3 || dst.cols() != 3 || src.rows() != dst.rows())
    throw InputError("umeyama: point sets must both be k×3 with the same k");
  if (src.rows() < 3) throw InputError("umeyama: need at least 3 point pairs, got " + std::to_string(src.rows()));
  if (!src.allFinite() || !dst.allFinite()) throw InputError("umeyama: points must be finite");
  const Eigen::MatrixXd centred = src.rowwise() - src.colwise().mean();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv(1) <= 1e-9 * std::max(sv(0), 1e-300)) throw InputError("umeyama: source points are collinear or coincident");
  const Eigen::Matrix4d T = Eigen::umeyama(src.transpose(), dst.transpose(), with_scale);
  Similarity s;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  s.scale = std::cbrt(sR.determinant());
  s.rotation = sR / s.scale;
  s.translation = T.topRightCorner<3, 1>();
  return s;
}

}  // namespace ratbody::geom
