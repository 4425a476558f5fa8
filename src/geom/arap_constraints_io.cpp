#include "ratbody/geom/arap_constraints_io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "ratbody/error.hpp"
#include "ratbody/atomic_file.hpp"

namespace ratbody::geom {

ArapConstraintFile read_arap_constraints(const std::string& path, const Mesh& mesh) {
  std::ifstream is(path);
  if (!is) throw InputError(path + ": cannot open");
  std::vector<Eigen::RowVector3d> hard_t, soft_t;
  ArapConstraintFile out;
  std::string line;
  long lineno = 0;
  while (std::getline(is, line)) {
    ++lineno;
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::vector<std::string> tok;
    for (std::string t; ls >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    const std::string& kind = tok[0];
    const bool vertex_form = kind == "hard_vertex" || kind == "soft_vertex";
    const bool soft = kind == "soft" || kind == "soft_vertex";
    if (kind != "hard" && kind != "soft" && !vertex_form)
      throw InputError(where + "unknown constraint '" + kind + "' (expected hard, hard_vertex, soft or soft_vertex)");
    const size_t expected = (vertex_form ? 5 : 8) + (soft ? 1 : 0);
    if (tok.size() != expected)
      throw InputError(where + kind + " takes " + std::to_string(expected - 1) + " fields, got " + std::to_string(tok.size() - 1));
    auto number = [&](size_t k, const char* field) {
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(tok[k].c_str(), &end);
      if (errno != 0 || end != tok[k].c_str() + tok[k].size() || !std::isfinite(v))
        throw InputError(where + field + " '" + tok[k] + "' is not a finite number");
      return v;
    };
    auto index = [&](size_t k, const char* field, long count) {
      errno = 0;
      char* end = nullptr;
      const long v = std::strtol(tok[k].c_str(), &end, 10);
      if (errno != 0 || end != tok[k].c_str() + tok[k].size() || v < 0 || v >= count)
        throw InputError(where + field + " '" + tok[k] + "' is not an index in [0, " + std::to_string(count) + ")");
      return static_cast<int>(v);
    };
    SurfacePoint p;
    size_t k = 2;
    if (vertex_form) {
      const int v = index(1, "VERTEX", mesh.num_vertices());
      bool found = false;
      for (int f = 0; f < mesh.num_faces() && !found; ++f)
        for (int c = 0; c < 3; ++c)
          if (mesh.F(f, c) == v) {
            p.face = f;
            p.bary = Eigen::Vector3d::Zero();
            p.bary(c) = 1.0;
            found = true;
            break;
          }
      if (!found) throw InputError(where + "vertex " + std::to_string(v) + " is in no face");
    } else {
      p.face = index(1, "FACE", mesh.num_faces());
      p.bary = Eigen::Vector3d(number(2, "B0"), number(3, "B1"), number(4, "B2"));
      if ((p.bary.array() < 0).any() || std::abs(p.bary.sum() - 1.0) > 1e-6)
        throw InputError(where + "barycentric coordinates must be >= 0 and sum to 1");
      k = 5;
    }
    const Eigen::RowVector3d target(number(k, "X"), number(k + 1, "Y"), number(k + 2, "Z"));
    if (soft) {
      const double w = number(k + 3, "W");
      if (w < 0) throw InputError(where + "weight W must be >= 0");
      out.constraints.soft.push_back(p);
      out.constraints.soft_weights.push_back(w);
      soft_t.push_back(target);
    } else {
      out.constraints.hard.push_back(p);
      hard_t.push_back(target);
    }
  }
  if (hard_t.empty() && soft_t.empty()) throw InputError(path + ": no constraints");
  out.targets.hard_targets.resize(static_cast<Eigen::Index>(hard_t.size()), 3);
  out.targets.soft_targets.resize(static_cast<Eigen::Index>(soft_t.size()), 3);
  for (size_t i = 0; i < hard_t.size(); ++i) out.targets.hard_targets.row(i) = hard_t[i];
  for (size_t i = 0; i < soft_t.size(); ++i) out.targets.soft_targets.row(i) = soft_t[i];
  return out;
}

void write_arap_constraints(const std::string& path, const ArapConstraintFile& file) {
  write_file_atomically(path, [&](std::ostream& os) {
    char buf[256];
    os << "# ratbody ARAP constraints (docs/geometry.md), mm\n";
    const auto& c = file.constraints;
    for (size_t i = 0; i < c.hard.size(); ++i) {
      const auto& p = c.hard[i];
      const auto t = file.targets.hard_targets.row(i);
      std::snprintf(buf, sizeof buf, "hard %d %.17g %.17g %.17g %.17g %.17g %.17g\n", p.face, p.bary(0), p.bary(1), p.bary(2),
                    t(0), t(1), t(2));
      os << buf;
    }
    for (size_t i = 0; i < c.soft.size(); ++i) {
      const auto& p = c.soft[i];
      const auto t = file.targets.soft_targets.row(i);
      std::snprintf(buf, sizeof buf, "soft %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", p.face, p.bary(0), p.bary(1),
                    p.bary(2), t(0), t(1), t(2), c.soft_weights[i]);
      os << buf;
    }
  });
}

}  // namespace ratbody::geom
