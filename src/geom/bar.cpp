#include <vector>

#include "ratbody/error.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/geom/weld.hpp"

namespace ratbody::geom {

Mesh bar(int nx, int ny, int nz, const Eigen::Vector3d& size) {
  if (nx < 1 || ny < 1 || nz < 1 || !(size.array() > 0).all()) throw InputError("bar: need >= 1 cell and positive size");
  const int n[3] = {nx, ny, nz};
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  // Each of the 6 sides: the axis it is normal to (a), at 0 or 1 (side), spanned by axes u, w with u × w = ±a.
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const int u = (a + 1) % 3, w = (a + 2) % 3;  // e_u × e_w = e_a
      const int base = static_cast<int>(v.size());
      for (int j = 0; j <= n[w]; ++j)
        for (int i = 0; i <= n[u]; ++i) {
          Eigen::Vector3d p;
          p(a) = side * size(a);
          p(u) = size(u) * i / n[u];
          p(w) = size(w) * j / n[w];
          v.push_back(p);
        }
      auto id = [&](int i, int j) { return base + j * (n[u] + 1) + i; };
      for (int j = 0; j < n[w]; ++j)
        for (int i = 0; i < n[u]; ++i) {
          int q[4] = {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)};  // counter-clockwise about +a
          if (side == 0) std::swap(q[1], q[3]);                                // outward is −a
          if ((i + j) % 2 == 0) {
            f.push_back({q[0], q[1], q[2]});
            f.push_back({q[0], q[2], q[3]});
          } else {
            f.push_back({q[0], q[1], q[3]});
            f.push_back({q[1], q[2], q[3]});
          }
        }
    }
  Mesh raw;
  raw.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  raw.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) raw.V.row(i) = v[i].transpose();
  for (size_t i = 0; i < f.size(); ++i) raw.F.row(i) = f[i].transpose();
  return remove_duplicate_vertices(raw, 1e-9 * size.maxCoeff()).mesh;
}

}  // namespace ratbody::geom
