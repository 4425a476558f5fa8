// A small software renderer for pictures of meshes (docs, debugging): orthographic, z-buffered, per-vertex
// colours interpolated over faces, Lambert shading from a light at the viewer. No GPU, no window.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

struct RenderView {
  double yaw_deg = 0.0;    // rotation about +z (up) of the mesh before viewing
  double pitch_deg = 0.0;  // then about the screen's horizontal axis (positive: look from above)
  int width = 480, height = 360;
  double margin = 0.05;    // fraction of the image left free around the mesh
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel, top row first
};

// The camera looks along −y of the rotated mesh, +z up on screen; the mesh is centred and scaled to fit.
// colors: n×3 per-vertex RGB in [0, 1] (values outside are clamped). Background white.
Image render_mesh(const Mesh& mesh, const Eigen::MatrixXd& colors, const RenderView& view);

// Diverging colour map for a signed scalar: blue (−max|f|) – white (0) – red (+max|f|), n×3.
Eigen::MatrixXd diverging_colors(const Eigen::VectorXd& f);

// Panels side by side (same height), written as PNG through a temporary file and a rename.
void write_png(const std::string& path, const std::vector<Image>& panels);

}  // namespace ratbody::geom
