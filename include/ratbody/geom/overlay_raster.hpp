// A z-buffered raster of a triangle mesh already projected into an image (camera_projection.hpp): per pixel the
// nearest surface's depth, how squarely it faces the camera (for shading by the normal) and which face it is, so
// that a caller can blend the surface over a video frame without the far side showing through. Triangles are
// filled between their projected corners (with a lens's distortion, small triangles follow it closely) with
// perspective-correct depth; a triangle with a corner that is not usable is left out.
#pragma once
#include <Eigen/Core>
#include <limits>
#include <vector>

#include "ratbody/geom/camera_projection.hpp"

namespace ratbody::geom {

struct SurfaceLayer {
  int width = 0, height = 0;
  std::vector<float> depth;   // mm along the optical axis; +inf where no surface is
  std::vector<float> facing;  // |cos| of the angle between the face's normal and the line of sight, 0..1
  std::vector<int> face;      // the face drawn, −1 where none
  bool covered(int x, int y) const { return face[static_cast<size_t>(y) * width + x] >= 0; }
  size_t covered_pixels() const;
};

// F: m×3 vertex indices into the projection's points. Pixel (x, y) is covered when its centre (x, y) lies in a
// projected triangle (OpenCV's convention: pixel centres at integer coordinates).
SurfaceLayer rasterize_projected(const Projection& projection, const Eigen::MatrixXi& F, int width, int height);

}  // namespace ratbody::geom
