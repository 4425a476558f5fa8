#include "ratbody/model/positional_encoding.hpp"

#include <cmath>
#include <numbers>

#include "ratbody/error.hpp"
#include "ratbody/geom/laplace_beltrami.hpp"

namespace ratbody::model {

Eigen::MatrixXd positional_coordinates(const Eigen::MatrixXd& phi, const Eigen::MatrixXi& F,
                                       const std::vector<geom::SurfacePoint>& points, const PositionalEncodingConfig& c) {
  if (c.eigenfunctions < 1 || c.frequencies < 1) throw InputError("positional encoding: E and L must be >= 1");
  if (phi.cols() < c.eigenfunctions + 1)
    throw InputError("positional encoding: needs " + std::to_string(c.eigenfunctions + 1) + " eigenfunctions, has " +
                     std::to_string(phi.cols()));
  const Eigen::MatrixXd coords = geom::interpolate_on_surface(phi, F, points);
  const int E = c.eigenfunctions;
  Eigen::MatrixXd out(static_cast<Eigen::Index>(points.size()), E);
  for (int i = 0; i < E; ++i) {
    const double range = phi.col(i + 1).cwiseAbs().maxCoeff();
    for (Eigen::Index p = 0; p < out.rows(); ++p) out(p, i) = range > 0 ? coords(p, i + 1) / range : 0.0;
  }
  return out;
}

Eigen::MatrixXd positional_features(const Eigen::MatrixXd& phi, const Eigen::MatrixXi& F,
                                    const std::vector<geom::SurfacePoint>& points, const PositionalEncodingConfig& c) {
  const Eigen::MatrixXd u = positional_coordinates(phi, F, points, c);
  const int E = c.eigenfunctions;
  Eigen::MatrixXd out(u.rows(), c.features());
  for (int i = 0; i < E; ++i)
    for (Eigen::Index p = 0; p < out.rows(); ++p)
      for (int l = 0; l < c.frequencies; ++l) {
        const double a = std::ldexp(std::numbers::pi, l) * u(p, i);
        out(p, 2 * (l * E + i)) = std::sin(a);
        out(p, 2 * (l * E + i) + 1) = std::cos(a);
      }
  return out;
}

}  // namespace ratbody::model
