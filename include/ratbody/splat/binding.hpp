// GaussianRat's binding (issue 18, item 1): 3D Gaussians bound to the faces of the dense surface mesh (S̃'s fixed
// connectivity, ARAP-fitted per frame by model::dense_surfaces), after GaussianAvatars (Qian et al. 2024).
//
// Gaussian g lives on face k = face[g] with corners v0, v1, v2 (F(k, 0..2)) and has these optimised parameters:
//   bary (3)          unnormalised barycentric place; β = softmax(bary), so the foot point stays inside the face
//   offset (1)        l′, mm along the face normal
//   pose_weights (D)  w; the normal distance is l = l′ + w·P̂, P̂ the frame's pose features (pose_features())
//   log_scale (3)     σ; the scales are s = exp(σ) · k_f, k_f the face's size
//   rotation (4)      quaternion (w x y z) in the face frame, normalised before use
//   opacity (1)       logit; α = sigmoid(opacity)
//   colour (3)        RGB in [0, 1] units (not clamped here; the rasteriser gets them as they are); with sh1, the
//                     colour's DC part (3DGS's 0.5 + C0·f_dc)
//   sh1 (9, optional) degree-1 spherical-harmonics coefficients, channel-major (ops.hpp SplatShColourOp): the colour
//                     seen from a camera is max(0, colour + the degree-1 terms of the view direction)
//
// The face frame (orthonormal, right-handed):  e1 = v1 − v0, e2 = v2 − v0, t = e1/|e1|, n = (e1 × e2)/|e1 × e2|,
// b = n × t,  F_f = [t b n] (columns);  face size k_f = (|e1| + h)/2 with h = |e1 × e2|/|e1| the height on e1.
// World place and covariance:
//   μ = Σ_i β_i v_i + l n,      R = F_f R(q/|q|),      Σ = R diag(s²) Rᵀ.
// Σ is handed on as its upper triangle (xx xy xz yy yz zz), mm². Everything here is double precision on the host:
// a few hundred flops per Gaussian (docs/gaussianrat.md says why the binding is not a kernel).
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace ratbody::model {
struct CanonicalModel;
struct PreparedFrame;
}  // namespace ratbody::model

namespace ratbody::splat {

// One row per Gaussian in every matrix.
struct BoundGaussians {
  Eigen::VectorXi face;          // n, fixed
  Eigen::MatrixXd bary;          // n×3
  Eigen::VectorXd offset;        // n, mm
  Eigen::MatrixXd pose_weights;  // n×D (D may be 0)
  Eigen::MatrixXd log_scale;     // n×3
  Eigen::MatrixXd rotation;      // n×4, w x y z
  Eigen::VectorXd opacity;       // n, logits
  Eigen::MatrixXd colour;        // n×3
  Eigen::MatrixXd sh1;           // n×9 (degree 1) or empty (degree 0: view-independent RGB)
  int size() const { return static_cast<int>(face.size()); }
  int sh_degree() const { return sh1.size() > 0 || sh1.cols() == 9 ? 1 : 0; }
  int pose_dim() const { return static_cast<int>(pose_weights.cols()); }
};

// The gradient of a loss with respect to every optimised field of BoundGaussians (same shapes; face unused)
// and to the mesh vertices.
struct BindingGradients {
  BoundGaussians params;     // face is copied from the input, the rest are gradients
  Eigen::MatrixXd vertices;  // V×3
};

// Gaussians in world space, the rasteriser's layout: one row per Gaussian.
struct WorldGaussians {
  Eigen::MatrixXd means;    // n×3, mm
  Eigen::MatrixXd covs;     // n×6, upper triangle xx xy xz yy yz zz, mm²
  Eigen::VectorXd opacity;  // n, in (0, 1)
  Eigen::MatrixXd colour;   // n×3
  Eigen::MatrixXd sh1;      // n×9 or empty, as BoundGaussians::sh1 (passed through unchanged by the binding)
  int size() const { return static_cast<int>(means.rows()); }
};

// The gradient of a loss with respect to WorldGaussians' entries (each of the six covariance entries is one
// variable: d/d cov_xy is the derivative with respect to the value that fills both Σ_xy and Σ_yx).
using WorldGradients = WorldGaussians;

// Throws InputError naming the field when a shape disagrees (rows of every field = face rows; pose_weights'
// columns = pose.size(); face ids in [0, F.rows())), or a value is not finite, or F does not index V.
void validate_binding(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                      const Eigen::VectorXd& pose);

// The frame of each face: rows k of `frames` hold F_f row-major (9 values), `size` k_f. Degenerate faces
// (zero area) throw InputError naming the face.
struct FaceFrames {
  Eigen::MatrixXd frames;  // F×9
  Eigen::VectorXd size;    // F
};
FaceFrames face_frames(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Forward: world Gaussians of the mesh V (on connectivity F) and pose features `pose` (D values).
WorldGaussians bind(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                    const Eigen::VectorXd& pose);

// Backward: from the gradient with respect to the world Gaussians to the gradient with respect to every
// parameter and every vertex (exact, by the chain rule through the construction above).
BindingGradients bind_backward(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                               const Eigen::VectorXd& pose, const WorldGradients& grad);

struct BindingInit {
  int per_face = 1;             // Gaussians per face (≥ 1)
  double opacity = 0.1;         // initial α
  double scale_in_plane = 0.5;  // exp(σ) along t and b (times the face size)
  double scale_normal = 0.1;    // exp(σ) along n
  Eigen::Vector3d colour = Eigen::Vector3d(0.5, 0.5, 0.5);
  double colour_jitter = 0.05;  // uniform ± on each channel
  int sh_degree = 0;            // 1: an sh1 field (n×9) starting at zero (the colour the same from every view)
  std::uint64_t seed = 1;
};
// per_face Gaussians on every face of a mesh with F.rows() faces: random barycentric places (seeded), offset 0,
// pose weights 0 (pose_dim columns), identity rotation, the scales, opacity and colour of `init`.
BoundGaussians init_binding(int faces, int pose_dim, const BindingInit& init);

// P̂ for the normal distances: the frame's keypoints in the model (body) frame of the normalisation as the network
// sees them (PreparedFrame::keypoints, P' = transform(P) / c_P), less
// their canonical places p̃ (so a rat in S̃'s pose has P̂ = 0), flattened k-major (x y z per keypoint);
// unobserved keypoints give 0. 3K values.
Eigen::VectorXd pose_features(const model::CanonicalModel& cm, const model::PreparedFrame& frame);

// The parameters of g for the Gaussians whose indices are `keep` (in that order).
BoundGaussians select(const BoundGaussians& g, const std::vector<int>& keep);
// a's Gaussians then b's (same pose_dim; InputError otherwise).
BoundGaussians concatenate(const BoundGaussians& a, const BoundGaussians& b);

}  // namespace ratbody::splat
