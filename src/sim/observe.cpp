#include "sim/observe.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "sim/shape.hpp"

namespace ratbody::sim {

std::array<std::uint8_t, 3> bead_rgb(const std::string& c) {
  if (c == "red") return {220, 30, 30};
  if (c == "black") return {15, 15, 15};
  if (c == "orange") return {250, 140, 20};
  return {30, 70, 230};  // blue
}

std::vector<Eigen::Vector3f> rat_colours(const Individual& ind) {
  std::vector<Eigen::Vector3f> c(ind.rig.skin.vertices.size(), Eigen::Vector3f(0.93f, 0.90f, 0.84f));  // white fur
  for (size_t v = 0; v < c.size(); ++v) {
    double tail = 0, paw = 0;
    for (const auto& [b, w] : ind.rig.skin.weights[v]) {
      const auto& n = ind.rig.skin.bone_body[b];
      if (n.rfind("vertebra_C", 0) == 0) tail += w;
      if (n.rfind("hand", 0) == 0 || n.rfind("finger", 0) == 0 || n.rfind("foot", 0) == 0 || n.rfind("toe", 0) == 0) paw += w;
    }
    Eigen::Vector3f skin(0.90f, 0.70f, 0.68f);  // pink skin of the tail and paws
    c[v] = c[v] * float(1 - std::min(1.0, tail + paw)) + skin * float(std::min(1.0, tail + paw));
  }
  return c;
}

namespace {
double triangulation_sigma(double mean_norm_mm) { return mean_norm_mm / std::sqrt(8.0 / M_PI); }
}  // namespace

std::vector<Eigen::Vector3d> measure_virtual_points(const FrameObservation& o, double noise_mm, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0, 1);
  const double sigma = triangulation_sigma(noise_mm);
  std::vector<Eigen::Vector3d> out;
  out.reserve(o.virtual_truth.size());
  for (const auto& X : o.virtual_truth) {
    Eigen::Vector3d e(g(rng), g(rng), g(rng));
    out.push_back(X + sigma * e);
  }
  return out;
}

FrameObservation observe(const Individual& ind, const Surface& s, const std::vector<Camera>& cams,
                         const ObserveOptions& opt, std::mt19937_64& rng) {
  FrameObservation o;
  const size_t nm = ind.markers.size();
  std::vector<Eigen::Vector3f> colours;
  if (opt.colour) colours = rat_colours(ind);
  for (const auto& m : ind.markers) o.marker_truth.push_back(marker_position(ind, m, s.vertices));
  o.marker_cameras.assign(nm, 0);
  if (opt.virtual_points) {
    for (const auto& m : *opt.virtual_points) o.virtual_truth.push_back(marker_position(ind, m, s.vertices));
    o.virtual_cameras.assign(opt.virtual_points->size(), 0);
  }
  const auto& kv = keypoint_vertices();
  o.keypoint_cameras.assign(kv.size(), 0);
  std::vector<Eigen::Vector3d> normals;
  if (opt.keypoint_dropout > 0) normals = vertex_normals(s.vertices, ind.rig.skin.faces);
  // Seen by a camera: turned to it, in its image, not behind something nearer (the markers' test).
  auto seen_by = [](const Camera& cam, const View& v, const Eigen::Vector3d& X, const Eigen::Vector3d& n) {
    if (n.dot(cam.centre() - X) <= 0) return false;
    Eigen::Vector2d px;
    if (!cam.project(X, px)) return false;
    int x = std::clamp(int(std::lround(px.x())), 0, cam.width - 1), y = std::clamp(int(std::lround(px.y())), 0, cam.height - 1);
    double depth = cam.to_camera(X).z();
    // A pixel covers depth / fx mm: allow that much slope besides the bead's own radius.
    return v.at(x, y) >= depth - (3.0 + 2.0 * depth / cam.fx);
  };
  // The views are independent: render them on the machine's cores (a view's pixels do not depend on how
  // many threads there are, so the bytes stay the same).
  std::vector<View> views(cams.size());
  {
    std::atomic<size_t> next{0};
    auto work = [&] {
      for (size_t c; (c = next++) < cams.size();)
        views[c] = render_view(cams[c], s.vertices, ind.rig.skin.faces, opt.colour ? &colours : nullptr);
    };
    unsigned n = std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < n && t < cams.size(); ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
  }
  for (size_t ci = 0; ci < cams.size(); ++ci) {
    const Camera& cam = cams[ci];
    View v = std::move(views[ci]);
    if (opt.keypoint_dropout > 0)
      for (size_t k = 0; k < kv.size(); ++k) o.keypoint_cameras[k] += seen_by(cam, v, s.vertices[kv[k]], normals[kv[k]]);
    std::vector<char> seen(nm, 0);
    for (size_t k = 0; k < nm; ++k) {
      if (!seen_by(cam, v, o.marker_truth[k], marker_normal(ind.markers[k], ind, s.vertices))) continue;
      seen[k] = 1;
      ++o.marker_cameras[k];
    }
    if (opt.virtual_points)  // before any bead is drawn: as the beads are tested
      for (size_t k = 0; k < opt.virtual_points->size(); ++k)
        o.virtual_cameras[k] += seen_by(cam, v, o.virtual_truth[k], marker_normal((*opt.virtual_points)[k], ind, s.vertices));
    if (opt.colour)
      for (size_t k = 0; k < nm; ++k)
        if (seen[k]) draw_bead(v, cam, o.marker_truth[k], 2.75, bead_rgb(ind.markers[k].colour), 3.0);
    o.views.push_back(std::move(v));
    o.marker_seen.push_back(std::move(seen));
  }
  // Triangulation error: isotropic Gaussian whose norm averages marker_noise_mm (sigma = mean / sqrt(8/pi)).
  std::normal_distribution<double> g(0, 1);
  double sigma = triangulation_sigma(opt.marker_noise_mm);
  for (size_t k = 0; k < nm; ++k) {
    Eigen::Vector3d e(g(rng), g(rng), g(rng));
    o.marker_measured.push_back(o.marker_truth[k] + sigma * e);
  }
  std::uniform_real_distribution<double> u(0, 1);
  for (int vtx : keypoint_vertices()) {
    Eigen::Vector3d X = s.vertices[vtx];
    o.keypoint_truth.push_back(X);
    Eigen::Vector3d e(g(rng), g(rng), g(rng));
    Eigen::Vector3d m = X + opt.keypoint_noise_mm * e;
    if (opt.keypoint_outlier_rate > 0 && u(rng) < opt.keypoint_outlier_rate) {
      Eigen::Vector3d d(g(rng), g(rng), g(rng));
      m += d.normalized() * (15.0 + 15.0 * u(rng));
    }
    o.keypoint_measured.push_back(m);
  }
  o.keypoint_observed.assign(kv.size(), 1);
  if (opt.keypoint_dropout > 0)  // drawn after the noise, so dropout 0 leaves every other draw as it was
    for (size_t k = 0; k < kv.size(); ++k) {
      double hidden = 1.0 - double(o.keypoint_cameras[k]) / double(cams.size());
      double p = o.keypoint_cameras[k] < 2 ? 1.0 : std::min(1.0, opt.keypoint_dropout * (1.0 + hidden));
      if (u(rng) < p) o.keypoint_observed[k] = 0;
    }
  return o;
}

}  // namespace ratbody::sim
