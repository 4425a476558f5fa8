// Strict OBJ and PLY readers and writers. Own small parsers rather than CGAL's IO: CGAL's read_OBJ/read_PLY
// report failure as a bool with no line or element, and the project's rule is that a bad file names where.
#include "ratbody/geom/mesh_io.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "ratbody/error.hpp"
#include "ratbody/atomic_file.hpp"

namespace ratbody::geom {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& where, const std::string& what) {
  throw InputError(path + ":" + where + ": " + what);
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

bool parse_long(const std::string& s, long& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtol(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> tokens;
  std::istringstream is(line);
  std::string t;
  while (is >> t) tokens.push_back(t);
  return tokens;
}

Mesh to_mesh(const std::vector<double>& v, const std::vector<int>& f) {
  Mesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(v.size() / 3), 3);
  mesh.F.resize(static_cast<Eigen::Index>(f.size() / 3), 3);
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int c = 0; c < 3; ++c) mesh.V(i, c) = v[3 * i + c];
  for (Eigen::Index i = 0; i < mesh.F.rows(); ++i)
    for (int c = 0; c < 3; ++c) mesh.F(i, c) = f[3 * i + c];
  return mesh;
}

void add_polygon(const std::string& path, const std::string& where, const std::vector<long>& poly, long nv,
                 std::vector<int>& faces) {
  if (poly.size() < 3) fail(path, where, "a face needs at least 3 vertices");
  for (long i : poly)
    if (i < 0 || i >= nv) fail(path, where, "vertex index " + std::to_string(i) + " out of range [0, " + std::to_string(nv) + ")");
  for (size_t k = 0; k < poly.size(); ++k)
    for (size_t l = k + 1; l < poly.size(); ++l)
      if (poly[k] == poly[l]) fail(path, where, "face repeats vertex " + std::to_string(poly[k]));
  for (size_t k = 1; k + 1 < poly.size(); ++k) {
    faces.push_back(static_cast<int>(poly[0]));
    faces.push_back(static_cast<int>(poly[k]));
    faces.push_back(static_cast<int>(poly[k + 1]));
  }
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// ---- PLY ---------------------------------------------------------------------------------------------
enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

bool ply_type(const std::string& s, PlyType& t) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::i8},    {"int8", PlyType::i8},    {"uchar", PlyType::u8},   {"uint8", PlyType::u8},
      {"short", PlyType::i16},  {"int16", PlyType::i16},  {"ushort", PlyType::u16}, {"uint16", PlyType::u16},
      {"int", PlyType::i32},    {"int32", PlyType::i32},  {"uint", PlyType::u32},   {"uint32", PlyType::u32},
      {"float", PlyType::f32},  {"float32", PlyType::f32}, {"double", PlyType::f64}, {"float64", PlyType::f64}};
  for (const auto& [n, ty] : names)
    if (s == n) {
      t = ty;
      return true;
    }
  return false;
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::i8: case PlyType::u8: return 1;
    case PlyType::i16: case PlyType::u16: return 2;
    case PlyType::i32: case PlyType::u32: case PlyType::f32: return 4;
    case PlyType::f64: return 8;
  }
  return 0;
}

bool is_integer_type(PlyType t) { return t != PlyType::f32 && t != PlyType::f64; }

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::u8, type = PlyType::f32;
};
struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> props;
};

// Reads one value of type t from a binary stream; false at end of file.
bool read_binary(std::istream& is, PlyType t, bool big_endian, double& out) {
  unsigned char buf[8];
  const size_t n = ply_size(t);
  if (!is.read(reinterpret_cast<char*>(buf), static_cast<std::streamsize>(n))) return false;
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(buf, buf + n);
  switch (t) {
    case PlyType::i8: { int8_t v; std::memcpy(&v, buf, 1); out = v; break; }
    case PlyType::u8: { uint8_t v; std::memcpy(&v, buf, 1); out = v; break; }
    case PlyType::i16: { int16_t v; std::memcpy(&v, buf, 2); out = v; break; }
    case PlyType::u16: { uint16_t v; std::memcpy(&v, buf, 2); out = v; break; }
    case PlyType::i32: { int32_t v; std::memcpy(&v, buf, 4); out = v; break; }
    case PlyType::u32: { uint32_t v; std::memcpy(&v, buf, 4); out = v; break; }
    case PlyType::f32: { float v; std::memcpy(&v, buf, 4); out = v; break; }
    case PlyType::f64: { double v; std::memcpy(&v, buf, 8); out = v; break; }
  }
  return true;
}

}  // namespace

Mesh read_obj(const std::string& path) {
  std::ifstream is(path);
  if (!is) throw InputError(path + ": cannot open");
  std::vector<double> verts;
  std::vector<int> faces;
  std::string line;
  long lineno = 0;
  while (std::getline(is, line)) {
    ++lineno;
    const std::string where = std::to_string(lineno);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    const auto tok = split_ws(line);
    if (tok.empty()) continue;
    const std::string& key = tok[0];
    if (key == "v") {
      if (tok.size() != 4 && tok.size() != 5 && tok.size() != 7)
        fail(path, where, "'v' needs x y z (optionally w, or r g b)");
      for (int c = 1; c <= 3; ++c) {
        double x;
        if (!parse_double(tok[c], x)) fail(path, where, "vertex coordinate '" + tok[c] + "' is not a finite number");
        verts.push_back(x);
      }
    } else if (key == "f") {
      std::vector<long> poly;
      const long nv = static_cast<long>(verts.size() / 3);
      for (size_t k = 1; k < tok.size(); ++k) {
        const std::string idx = tok[k].substr(0, tok[k].find('/'));
        long i;
        if (!parse_long(idx, i) || i == 0) fail(path, where, "face index '" + tok[k] + "' is not a nonzero integer");
        poly.push_back(i > 0 ? i - 1 : nv + i);  // negative: relative to the end
      }
      add_polygon(path, where, poly, nv, faces);
    } else if (key == "vt" || key == "vn" || key == "vp" || key == "o" || key == "g" || key == "s" ||
               key == "usemtl" || key == "mtllib") {
      continue;  // not geometry we use
    } else {
      fail(path, where, "unsupported OBJ statement '" + key + "'");
    }
  }
  if (verts.empty()) throw InputError(path + ": no vertices");
  return to_mesh(verts, faces);
}

Mesh read_ply(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw InputError(path + ": cannot open");
  return read_ply(is, path);
}

Mesh read_ply(std::istream& is, const std::string& path) {
  std::string line;
  long lineno = 0;
  auto header_line = [&]() {
    if (!std::getline(is, line)) throw InputError(path + ": header ends before end_header");
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return split_ws(line);
  };
  if (auto t = header_line(); t.size() != 1 || t[0] != "ply") fail(path, "1", "not a PLY file (first line must be 'ply')");
  enum { ascii, binary_le, binary_be } format = ascii;
  bool have_format = false;
  std::vector<PlyElement> elements;
  for (;;) {
    const auto t = header_line();
    const std::string where = std::to_string(lineno);
    if (t.empty()) continue;
    if (t[0] == "end_header") break;
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format") {
      if (t.size() != 3 || t[2] != "1.0") fail(path, where, "expected 'format <type> 1.0'");
      if (t[1] == "ascii") format = ascii;
      else if (t[1] == "binary_little_endian") format = binary_le;
      else if (t[1] == "binary_big_endian") format = binary_be;
      else fail(path, where, "unknown PLY format '" + t[1] + "'");
      have_format = true;
    } else if (t[0] == "element") {
      long n;
      if (t.size() != 3 || !parse_long(t[2], n) || n < 0) fail(path, where, "expected 'element <name> <count>'");
      elements.push_back({t[1], n, {}});
    } else if (t[0] == "property") {
      if (elements.empty()) fail(path, where, "property before any element");
      PlyProperty p;
      if (t.size() == 5 && t[1] == "list") {
        p.is_list = true;
        if (!ply_type(t[2], p.count_type) || !is_integer_type(p.count_type) || !ply_type(t[3], p.type))
          fail(path, where, "bad list property types");
        p.name = t[4];
      } else if (t.size() == 3) {
        if (!ply_type(t[1], p.type)) fail(path, where, "unknown property type '" + t[1] + "'");
        p.name = t[2];
      } else {
        fail(path, where, "expected 'property <type> <name>' or 'property list <count type> <type> <name>'");
      }
      elements.back().props.push_back(p);
    } else {
      fail(path, where, "unknown header keyword '" + t[0] + "'");
    }
  }
  if (!have_format) throw InputError(path + ": header has no 'format' line");

  std::vector<double> verts;
  std::vector<int> faces;
  bool have_vertices = false;
  long nv = 0;
  for (const PlyElement& el : elements) {
    int ix = -1, iy = -1, iz = -1, iidx = -1;
    for (int k = 0; k < static_cast<int>(el.props.size()); ++k) {
      const auto& p = el.props[k];
      if (el.name == "vertex" && !p.is_list) {
        if (p.name == "x") ix = k;
        if (p.name == "y") iy = k;
        if (p.name == "z") iz = k;
      }
      if (el.name == "face" && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) iidx = k;
    }
    if (el.name == "vertex") {
      if (ix < 0 || iy < 0 || iz < 0) throw InputError(path + ": element vertex lacks x, y or z");
      have_vertices = true;
      nv = el.count;
    }
    if (el.name == "face") {
      if (iidx < 0) throw InputError(path + ": element face lacks a vertex_indices list");
      if (!have_vertices) throw InputError(path + ": element face comes before element vertex");
    }
    for (long e = 0; e < el.count; ++e) {
      const std::string where = "element " + el.name + " " + std::to_string(e);
      std::vector<std::string> tok;
      size_t next = 0;
      if (format == ascii) {
        do {
          if (!std::getline(is, line)) fail(path, where, "file ends early");
          ++lineno;
          if (!line.empty() && line.back() == '\r') line.pop_back();
          tok = split_ws(line);
        } while (tok.empty());
      }
      auto value = [&](PlyType ty) {
        double x = 0.0;
        if (format == ascii) {
          if (next >= tok.size()) fail(path, where + " (line " + std::to_string(lineno) + ")", "too few values");
          const std::string& s = tok[next++];
          bool ok;
          if (is_integer_type(ty)) {
            long l;
            ok = parse_long(s, l);
            x = static_cast<double>(l);
          } else {
            ok = parse_double(s, x);
          }
          if (!ok) fail(path, where + " (line " + std::to_string(lineno) + ")", "bad value '" + s + "'");
        } else if (!read_binary(is, ty, format == binary_be, x)) {
          fail(path, where, "file ends early");
        }
        return x;
      };
      double xyz[3] = {0, 0, 0};
      std::vector<long> poly;
      for (int k = 0; k < static_cast<int>(el.props.size()); ++k) {
        const auto& p = el.props[k];
        if (p.is_list) {
          const double n = value(p.count_type);
          if (n < 0) fail(path, where, "negative list length");
          for (long i = 0; i < static_cast<long>(n); ++i) {
            const double x = value(p.type);
            if (k == iidx) poly.push_back(static_cast<long>(x));
          }
        } else {
          const double x = value(p.type);
          if (!std::isfinite(x)) fail(path, where, "value of '" + p.name + "' is not finite");
          if (k == ix) xyz[0] = x;
          if (k == iy) xyz[1] = x;
          if (k == iz) xyz[2] = x;
        }
      }
      if (format == ascii && next != tok.size()) fail(path, where + " (line " + std::to_string(lineno) + ")", "too many values");
      if (el.name == "vertex") verts.insert(verts.end(), xyz, xyz + 3);
      if (el.name == "face") add_polygon(path, where, poly, nv, faces);
    }
  }
  if (!have_vertices) throw InputError(path + ": no element vertex");
  if (format != ascii) {
    char extra;
    if (is.read(&extra, 1)) throw InputError(path + ": bytes after the last element");
  } else {
    while (std::getline(is, line))
      if (!split_ws(line).empty()) throw InputError(path + ":" + std::to_string(++lineno) + ": data after the last element");
  }
  return to_mesh(verts, faces);
}

Mesh read_mesh(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") return read_obj(path);
  if (ext == ".ply") return read_ply(path);
  throw InputError(path + ": unknown mesh extension '" + ext + "' (expected .obj or .ply)");
}

void write_obj(const std::string& path, const Mesh& mesh) {
  write_file_atomically(path, [&](std::ostream& os) {
    char buf[128];
    os << "# ratbody mesh: " << mesh.num_vertices() << " vertices, " << mesh.num_faces() << " faces\n";
    for (int i = 0; i < mesh.num_vertices(); ++i) {
      std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
      os << buf;
    }
    for (int f = 0; f < mesh.num_faces(); ++f)
      os << "f " << mesh.F(f, 0) + 1 << ' ' << mesh.F(f, 1) + 1 << ' ' << mesh.F(f, 2) + 1 << '\n';
  });
}

void write_ply(const std::string& path, const Mesh& mesh) {
  write_file_atomically(path, [&](std::ostream& os) {
    os << "ply\nformat binary_little_endian 1.0\ncomment ratbody mesh, units mm\n"
       << "element vertex " << mesh.num_vertices() << "\nproperty double x\nproperty double y\nproperty double z\n"
       << "element face " << mesh.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
    auto put = [&](auto v) {
      unsigned char b[sizeof v];
      std::memcpy(b, &v, sizeof v);
      if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof v);
      os.write(reinterpret_cast<const char*>(b), sizeof v);
    };
    for (int i = 0; i < mesh.num_vertices(); ++i)
      for (int c = 0; c < 3; ++c) put(static_cast<double>(mesh.V(i, c)));
    for (int f = 0; f < mesh.num_faces(); ++f) {
      put(static_cast<uint8_t>(3));
      for (int c = 0; c < 3; ++c) put(static_cast<int32_t>(mesh.F(f, c)));
    }
  });
}

void write_mesh(const std::string& path, const Mesh& mesh) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") return write_obj(path, mesh);
  if (ext == ".ply") return write_ply(path, mesh);
  throw InputError(path + ": unknown mesh extension '" + ext + "' (expected .obj or .ply)");
}

}  // namespace ratbody::geom
