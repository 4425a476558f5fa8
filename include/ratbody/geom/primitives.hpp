// Small closed meshes the tests make themselves.
#pragma once
#include <Eigen/Core>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

// Icosahedron subdivided `subdivisions` times (each triangle into four, new vertices pushed to the sphere):
// 10·4^s + 2 vertices, 20·4^s faces, outward-facing, centred at the origin.
Mesh icosphere(int subdivisions, double radius = 1.0);

// The closed surface of the box [0, size.x]×[0, size.y]×[0, size.z] with a regular grid of nx×ny×nz cells
// (each quad split into two triangles along alternating diagonals), outward-facing, welded.
Mesh bar(int nx, int ny, int nz, const Eigen::Vector3d& size);

}  // namespace ratbody::geom
