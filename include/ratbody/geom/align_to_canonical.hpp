// Bringing one rat's reference frame onto the canonical surface S̃ (RatBodyFormer §3, DESIGN.md).
#pragma once
#include <limits>
#include <vector>

#include "ratbody/geom/mesh.hpp"
#include "ratbody/geom/umeyama.hpp"

namespace ratbody::geom {

// S̃ and the places p̃_i of the K keypoints on it.
struct CanonicalSurface {
  Mesh mesh;
  std::vector<SurfacePoint> keypoints;
};

struct AlignmentOptions {
  int outer_iterations = 5;   // closest-point updates
  int arap_iterations = 10;   // ARAP iterations per update (warm-started)
  double soft_weight = 1.0;   // weight of each marker's closest-point constraint (see ArapConstraints)
  // Markers farther than this from the current surface (mm, canonical frame) get no soft constraint in that
  // round (outliers, beads on the tail tip); infinity keeps them all.
  double max_marker_distance = std::numeric_limits<double>::infinity();
};

struct Alignment {
  Similarity similarity;  // the rat's frame → canonical frame (Umeyama on the keypoints): x ↦ s R x + t
  Eigen::MatrixXd deformed;  // S̃'s vertices after ARAP onto the rat (canonical frame), same faces as S̃
  std::vector<SurfacePoint> markers;  // b̃_j: each marker's place on S̃ (face + barycentric)
  Eigen::VectorXd marker_distance;    // each marker's distance from the deformed surface (canonical frame, mm)
  Eigen::VectorXd keypoint_error;     // each keypoint's distance from its target after ARAP (≈ 0, hard)
};

// 1. similarity = umeyama(rat keypoints → S̃'s keypoint positions), applied to the rat's keypoints P and markers B;
// 2. repeat outer_iterations times: closest points of the markers on the current deformed S̃ become soft
//    constraints (their face + barycentric, target the marker), the keypoints p̃_i hard constraints (target P),
//    and ARAP deforms S̃ (factorised anew, since the soft set changed), warm-started from the last result;
// 3. each marker's closest point on the final deformed S̃ is its place b̃_j (a point of S̃ by face + barycentric).
// keypoints: K×3 (same order as canonical.keypoints, K ≥ 3); markers: N×3; both in mm in the rat's frame.
Alignment align_to_canonical(const CanonicalSurface& canonical, const Eigen::MatrixXd& keypoints,
                             const Eigen::MatrixXd& markers, const AlignmentOptions& options = {});

}  // namespace ratbody::geom
