// Weld by position with a uniform hash grid of cell size `tolerance`: a vertex is compared only with the
// representatives in its own and the 26 neighbouring cells.
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>

#include "ratbody/error.hpp"
#include "ratbody/geom/weld.hpp"

namespace ratbody::geom {

WeldResult remove_duplicate_vertices(const Mesh& mesh, double tolerance) {
  if (!(tolerance >= 0.0)) throw InputError("remove_duplicate_vertices: tolerance must be >= 0");
  const int n = mesh.num_vertices();
  WeldResult out;
  out.old_to_new.assign(n, -1);
  std::vector<int> representative;  // new index -> old index
  if (tolerance == 0.0) {
    std::map<std::array<double, 3>, int> seen;
    for (int i = 0; i < n; ++i) {
      auto [it, inserted] = seen.try_emplace({mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2)}, static_cast<int>(representative.size()));
      if (inserted) representative.push_back(i);
      out.old_to_new[i] = it->second;
    }
  } else {
    struct Hash {
      size_t operator()(const std::array<long long, 3>& k) const {
        return static_cast<size_t>(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
      }
    };
    std::unordered_map<std::array<long long, 3>, std::vector<int>, Hash> grid;  // cell -> new indices
    for (int i = 0; i < n; ++i) {
      const Eigen::RowVector3d p = mesh.V.row(i);
      std::array<long long, 3> cell;
      for (int c = 0; c < 3; ++c) cell[c] = static_cast<long long>(std::floor(p(c) / tolerance));
      int found = -1;
      for (int dx = -1; dx <= 1 && found < 0; ++dx)
        for (int dy = -1; dy <= 1 && found < 0; ++dy)
          for (int dz = -1; dz <= 1 && found < 0; ++dz) {
            auto it = grid.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
            if (it == grid.end()) continue;
            for (int r : it->second)
              if ((mesh.V.row(representative[r]) - p).norm() <= tolerance && (found < 0 || r < found)) found = r;
          }
      if (found < 0) {
        found = static_cast<int>(representative.size());
        representative.push_back(i);
        grid[cell].push_back(found);
      }
      out.old_to_new[i] = found;
    }
  }
  out.mesh.V.resize(static_cast<Eigen::Index>(representative.size()), 3);
  for (size_t r = 0; r < representative.size(); ++r) out.mesh.V.row(r) = mesh.V.row(representative[r]);
  std::vector<Eigen::Vector3i> faces;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3i t(out.old_to_new[mesh.F(f, 0)], out.old_to_new[mesh.F(f, 1)], out.old_to_new[mesh.F(f, 2)]);
    if (t(0) == t(1) || t(1) == t(2) || t(0) == t(2)) {
      ++out.dropped_faces;
      continue;
    }
    faces.push_back(t);
  }
  out.mesh.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) out.mesh.F.row(f) = faces[f].transpose();
  return out;
}

}  // namespace ratbody::geom
