#include "ratbody/geom/align_to_canonical.hpp"

#include <string>

#include "ratbody/error.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/closest_point.hpp"

namespace ratbody::geom {

Alignment align_to_canonical(const CanonicalSurface& canonical, const Eigen::MatrixXd& keypoints,
                             const Eigen::MatrixXd& markers, const AlignmentOptions& options) {
  const Mesh& S = canonical.mesh;
  const int K = static_cast<int>(canonical.keypoints.size());
  if (keypoints.rows() != K || keypoints.cols() != 3)
    throw InputError("align_to_canonical: " + std::to_string(keypoints.rows()) + " keypoints given, the canonical surface has " +
                     std::to_string(K));
  if (markers.cols() != 3 && markers.rows() > 0) throw InputError("align_to_canonical: markers must be N×3");
  if (!markers.allFinite()) throw InputError("align_to_canonical: markers must be finite");
  if (options.outer_iterations < 1 || options.arap_iterations < 1 || !(options.soft_weight >= 0))
    throw InputError("align_to_canonical: iterations must be >= 1 and the soft weight >= 0");

  Eigen::MatrixXd canon_kp(K, 3);
  for (int i = 0; i < K; ++i) canon_kp.row(i) = surface_point_position(S.V, S.F, canonical.keypoints[i]).transpose();
  Alignment out;
  out.similarity = umeyama_similarity(keypoints, canon_kp, true);
  const Eigen::MatrixXd P = out.similarity.apply(keypoints);
  const Eigen::MatrixXd B = markers.rows() > 0 ? out.similarity.apply(markers) : Eigen::MatrixXd(0, 3);

  Eigen::MatrixXd U = S.V;
  for (int outer = 0; outer < options.outer_iterations; ++outer) {
    const ClosestPointTree tree(Mesh{U, S.F});
    ArapConstraints cons;
    cons.hard = canonical.keypoints;
    Eigen::MatrixXd soft_targets(B.rows(), 3);
    int s = 0;
    for (Eigen::Index j = 0; j < B.rows(); ++j) {
      const ClosestPoint cp = tree.query(Eigen::Vector3d(B.row(j).transpose()));
      if (cp.distance > options.max_marker_distance) continue;
      cons.soft.push_back(cp.where);
      cons.soft_weights.push_back(options.soft_weight);
      soft_targets.row(s++) = B.row(j);
    }
    soft_targets.conservativeResize(s, 3);
    const Arap arap(S, cons);
    U = arap.solve(ArapFrame{P, soft_targets}, options.arap_iterations, U);
  }
  out.deformed = U;
  const ClosestPointTree tree(Mesh{U, S.F});
  out.markers.resize(B.rows());
  out.marker_distance.resize(B.rows());
  for (Eigen::Index j = 0; j < B.rows(); ++j) {
    const ClosestPoint cp = tree.query(Eigen::Vector3d(B.row(j).transpose()));
    out.markers[j] = cp.where;
    out.marker_distance(j) = cp.distance;
  }
  out.keypoint_error.resize(K);
  for (int i = 0; i < K; ++i)
    out.keypoint_error(i) = (surface_point_position(U, S.F, canonical.keypoints[i]) - P.row(i).transpose()).norm();
  return out;
}

}  // namespace ratbody::geom
