// Welding: merge vertices that share a position (e.g. duplicated along UV seams).
#pragma once
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

struct WeldResult {
  Mesh mesh;                    // welded mesh; faces that became degenerate are dropped
  std::vector<int> old_to_new;  // for every input vertex, its welded vertex
  int dropped_faces = 0;
};

// Two vertices are merged when they lie within `tolerance` (Euclidean, mm) of the first vertex of a weld
// group; tolerance 0 merges exactly equal positions. Each welded vertex keeps the position of its
// lowest-index input vertex, and welded vertices are numbered in order of first appearance (deterministic).
WeldResult remove_duplicate_vertices(const Mesh& mesh, double tolerance = 0.0);

}  // namespace ratbody::geom
