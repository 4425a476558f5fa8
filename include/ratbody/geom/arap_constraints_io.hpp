// The ARAP constraints file (docs/geometry.md): one constraint per line, read strictly.
//
//   # comment (anywhere after '#'); blank lines are ignored; units mm
//   hard FACE B0 B1 B2 X Y Z          surface point (face, barycentric) pinned to (X, Y, Z)
//   hard_vertex VERTEX X Y Z          a vertex pinned (stored as a corner of its lowest-index face)
//   soft FACE B0 B1 B2 X Y Z W        surface point pulled towards (X, Y, Z) with weight W >= 0
//   soft_vertex VERTEX X Y Z W
//
// Indices are zero-based; barycentric coordinates must be >= 0 and sum to 1 (within 1e-6).
#pragma once
#include <string>

#include "ratbody/geom/arap.hpp"

namespace ratbody::geom {

struct ArapConstraintFile {
  ArapConstraints constraints;
  ArapFrame targets;
};

// InputError naming path:line and the field on any malformed line, index out of range for `mesh`, or bad
// coordinates/weights; also when the file holds no constraint.
ArapConstraintFile read_arap_constraints(const std::string& path, const Mesh& mesh);
void write_arap_constraints(const std::string& path, const ArapConstraintFile& file);

}  // namespace ratbody::geom
