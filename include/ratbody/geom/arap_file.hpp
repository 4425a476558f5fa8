// One-off ARAP deformation from files (what `ratbody arap` runs). No Eigen in this header.
#pragma once
#include <string>

namespace ratbody::geom {

struct ArapFileSummary {
  int vertices = 0, faces = 0, hard = 0, soft = 0, iterations = 0;
  double bbox_diagonal = 0;      // of the input mesh, mm
  double max_hard_residual = 0;  // max distance of a hard point from its target after the solve, mm
  double energy = 0;             // ARAP + soft energy of the result
  double factor_ms = 0, solve_ms = 0;
};

// Reads the mesh (.obj/.ply) and the constraints (docs/geometry.md), deforms with `iterations` ARAP
// iterations (warm-started from init_path's vertices when given: a mesh with the same number of vertices),
// writes the result to out_path (.obj/.ply, same faces) through a temporary file. InputError on bad input.
ArapFileSummary arap_deform_file(const std::string& mesh_path, const std::string& constraints_path,
                                 const std::string& out_path, int iterations, const std::string& init_path = "");

}  // namespace ratbody::geom
