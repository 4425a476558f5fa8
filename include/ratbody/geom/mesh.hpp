// A triangle mesh and a point on it. Units mm, right-handed, +z up (DESIGN.md).
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ratbody::geom {

// V: n×3 vertex positions; F: m×3 vertex indices of counter-clockwise (outward-facing) triangles.
struct Mesh {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  int num_vertices() const { return static_cast<int>(V.rows()); }
  int num_faces() const { return static_cast<int>(F.rows()); }
};

// A point on a mesh: face index and barycentric coordinates (b0, b1, b2), b0 + b1 + b2 = 1, weights of the
// face's corners F(face, 0..2). Keypoints and markers live on the surface as these, never as vertex ids.
struct SurfacePoint {
  int face = 0;
  Eigen::Vector3d bary = Eigen::Vector3d(1.0, 0.0, 0.0);
};

// The position of p on the mesh with vertex positions V (any pose of the same connectivity).
Eigen::Vector3d surface_point_position(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const SurfacePoint& p);

// Length of the bounding-box diagonal of V (the tests' length scale).
double bounding_box_diagonal(const Eigen::MatrixXd& V);

// Total surface area Σ_f ½‖(v1 − v0) × (v2 − v0)‖.
double surface_area(const Mesh& mesh);

// Throws InputError (naming `what`) unless F indexes V, has no repeated corner in a face, and V is finite.
void validate_mesh(const Mesh& mesh, const std::string& what);

}  // namespace ratbody::geom
