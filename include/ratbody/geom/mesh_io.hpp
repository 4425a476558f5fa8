// Reading and writing triangle meshes: Wavefront OBJ and PLY (ascii, binary little/big endian).
//
// The readers are strict: anything they do not understand is an InputError naming the file and the line
// (OBJ, ascii PLY header) or the element (binary/ascii PLY body). Polygons with more than three corners are
// fan-triangulated (0,1,2), (0,2,3), ...; texture coordinates, normals, groups and materials are ignored.
// The writers write through a temporary and rename (ratbody/atomic_file.hpp), so no file is ever half-written.
#pragma once
#include <iosfwd>
#include <string>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

Mesh read_obj(const std::string& path);
Mesh read_ply(const std::string& path);
// The same from a binary stream (an embedded asset); `source` names it in errors.
Mesh read_ply(std::istream& is, const std::string& source);
// By extension (.obj or .ply, case-insensitive); any other extension is an InputError.
Mesh read_mesh(const std::string& path);

// OBJ: `v x y z` with 17 significant digits, `f a b c` one-based.
void write_obj(const std::string& path, const Mesh& mesh);
// PLY: binary_little_endian, double x y z, face list uchar int vertex_indices.
void write_ply(const std::string& path, const Mesh& mesh);
void write_mesh(const std::string& path, const Mesh& mesh);

}  // namespace ratbody::geom
