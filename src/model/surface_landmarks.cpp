#include "ratbody/model/surface_landmarks.hpp"

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include "ratbody/error.hpp"

namespace ratbody::model {
namespace {

// Shortest edge-path lengths from the vertices of one face (weighted by their distance to the surface point,
// so the start is the point itself); prev: the path's previous vertex (-1 at a start).
void geodesic_from(const geom::Mesh& m, const geom::SurfacePoint& p, std::vector<double>& dist, std::vector<int>& prev) {
  const int n = m.num_vertices();
  std::vector<std::vector<std::pair<int, double>>> adj(n);
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = m.F(f, c), b = m.F(f, (c + 1) % 3);
      const double w = (m.V.row(a) - m.V.row(b)).norm();
      adj[a].push_back({b, w}), adj[b].push_back({a, w});
    }
  dist.assign(n, std::numeric_limits<double>::infinity());
  prev.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  const Eigen::Vector3d x = geom::surface_point_position(m.V, m.F, p);
  for (int c = 0; c < 3; ++c) {
    const int v = m.F(p.face, c);
    dist[v] = std::min(dist[v], (m.V.row(v).transpose() - x).norm());
    q.push({dist[v], v});
  }
  while (!q.empty()) {
    const auto [d, v] = q.top();
    q.pop();
    if (d > dist[v]) continue;
    for (const auto& [u, w] : adj[v])
      if (d + w < dist[u]) dist[u] = d + w, prev[u] = v, q.push({dist[u], u});
  }
}

int keypoint_index(const CanonicalModel& cm, const std::string& name) {
  for (int k = 0; k < cm.K(); ++k)
    if (cm.keypoint_names[k] == name) return k;
  throw InputError("surface landmarks: the model has no " + name + " keypoint to find the tail from");
}

geom::SurfacePoint at_vertex(const geom::Mesh& m, int v) {
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c)
      if (m.F(f, c) == v) {
        geom::SurfacePoint p;
        p.face = f, p.bary = Eigen::Vector3d::Zero(), p.bary(c) = 1.0;
        return p;
      }
  throw InputError("surface landmarks: vertex " + std::to_string(v) + " is in no face");
}

}  // namespace

double tail_fraction(const std::string& name) {
  if (name == "tail_middle") return 0.5;
  if (name == "tail_end") return 1.0;
  if (name.rfind("tail:", 0) == 0) {
    char* end = nullptr;
    const double f = std::strtod(name.c_str() + 5, &end);
    if (end && *end == 0 && end != name.c_str() + 5 && f > 0.0 && f <= 1.0) return f;
  }
  throw InputError("surface landmarks: unknown landmark '" + name +
                   "' (known: tail_middle, tail_end, tail:F with 0 < F <= 1 the share of the tail's length from its base)");
}

std::vector<geom::SurfacePoint> surface_landmark_places(const CanonicalModel& cm, const std::vector<std::string>& names) {
  std::vector<double> fractions;
  for (const auto& n : names) fractions.push_back(tail_fraction(n));
  const geom::Mesh& m = cm.surface;
  std::vector<double> from_base, from_nose;
  std::vector<int> prev, unused;
  geodesic_from(m, cm.keypoint_places[keypoint_index(cm, "tail_base")], from_base, prev);
  geodesic_from(m, cm.keypoint_places[keypoint_index(cm, "nose")], from_nose, unused);
  int end = -1;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (std::isfinite(from_base[v]) && from_base[v] < from_nose[v] && (end < 0 || from_base[v] > from_base[end])) end = v;
  if (end < 0 || prev[end] < 0) throw InputError("surface landmarks: the canonical surface has no tail behind its tail base");
  std::vector<geom::SurfacePoint> out;
  for (double f : fractions) {
    int v = end;  // walk back from the end to the last vertex at least f of the way along the path
    while (prev[v] >= 0 && from_base[prev[v]] >= f * from_base[end]) v = prev[v];
    out.push_back(at_vertex(m, v));
  }
  return out;
}

}  // namespace ratbody::model
