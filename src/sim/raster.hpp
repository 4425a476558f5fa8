// A z-buffered CPU rasterizer for one camera view of a triangle mesh: depth (mm along the optical axis),
// silhouette mask and an optional shaded colour image. Vertices are projected with the camera's distortion;
// triangles are filled between the projected vertices with perspective-correct depth.
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "sim/dome.hpp"

namespace ratbody::sim {

struct View {
  int width = 0, height = 0;
  std::vector<float> depth;          // +inf where nothing was drawn
  std::vector<std::uint8_t> mask;    // 255 on the rat, 0 elsewhere
  std::vector<std::uint8_t> rgb;     // width*height*3 when colour was asked for
  float at(int x, int y) const { return depth[size_t(y) * width + x]; }
};

// `colour`: per-vertex RGB in [0,1] for a shaded image (nullptr: depth and mask only).
View render_view(const Camera& cam, const std::vector<Eigen::Vector3d>& vertices,
                 const std::vector<std::array<int, 3>>& faces, const std::vector<Eigen::Vector3f>* colour = nullptr);

// Paint a filled disc (a bead) of world radius `radius_mm` at X if it is not hidden (depth test with `tol_mm`).
void draw_bead(View& view, const Camera& cam, const Eigen::Vector3d& X, double radius_mm,
               const std::array<std::uint8_t, 3>& rgb, double tol_mm);

}  // namespace ratbody::sim
