#include "sim/skin.hpp"

#include <cmath>
#include <cstring>
#include <map>

#include "ratbody/error.hpp"

namespace ratbody::sim {
namespace {

struct Reader {
  std::span<const std::uint8_t> b;
  const std::string& source;
  size_t at = 0;
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(source + ": byte " + std::to_string(at) + ": " + what);
  }
  void need(size_t n, const char* what) const {
    if (b.size() - at < n) fail(std::string("file ends inside ") + what);
  }
  std::int32_t i32(const char* what) {
    need(4, what);
    std::uint32_t u = std::uint32_t(b[at]) | std::uint32_t(b[at + 1]) << 8 | std::uint32_t(b[at + 2]) << 16 |
                      std::uint32_t(b[at + 3]) << 24;
    at += 4;
    std::int32_t v;
    std::memcpy(&v, &u, 4);
    return v;
  }
  float f32(const char* what) {
    std::int32_t v = i32(what);
    float f;
    std::memcpy(&f, &v, 4);
    if (!std::isfinite(f)) {
      at -= 4;
      fail(std::string("non-finite number in ") + what);
    }
    return f;
  }
  std::int32_t count(const char* what, std::int32_t max) {
    std::int32_t n = i32(what);
    if (n < 0 || n > max) {
      at -= 4;
      fail(std::string(what) + " = " + std::to_string(n) + " is out of range");
    }
    return n;
  }
};

}  // namespace

Skin read_skn(std::span<const std::uint8_t> bytes, const std::string& source) {
  Reader r{bytes, source};
  const std::int32_t kMax = 1 << 24;
  std::int32_t nvert = r.count("nvert", kMax), ntex = r.count("ntexcoord", kMax), nface = r.count("nface", kMax),
               nbone = r.count("nbone", 1 << 16);
  if (ntex != 0 && ntex != nvert)
    r.fail("ntexcoord must be 0 or nvert");
  Skin s;
  s.vertices.resize(nvert);
  for (auto& v : s.vertices)
    for (int k = 0; k < 3; ++k) v[k] = r.f32("vertex positions");
  s.texcoords.resize(2 * size_t(ntex));
  for (auto& t : s.texcoords) t = r.f32("texture coordinates");
  s.faces.resize(nface);
  for (auto& f : s.faces)
    for (int k = 0; k < 3; ++k) {
      f[k] = r.i32("faces");
      if (f[k] < 0 || f[k] >= nvert) {
        r.at -= 4;
        r.fail("face vertex " + std::to_string(f[k]) + " out of range");
      }
    }
  std::vector<double> total(nvert, 0.0);
  for (int i = 0; i < nbone; ++i) {
    SkinBone bone;
    r.need(40, "bone name");
    const char* name = reinterpret_cast<const char*>(bytes.data() + r.at);
    bone.body.assign(name, strnlen(name, 40));
    if (bone.body.empty()) r.fail("bone " + std::to_string(i) + " has an empty body name");
    r.at += 40;
    for (int k = 0; k < 3; ++k) bone.bind_pos[k] = r.f32("bind position");
    double q[4];
    for (double& x : q) x = r.f32("bind quaternion");
    bone.bind_quat = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    if (bone.bind_quat.norm() < 1e-6) r.fail("bone '" + bone.body + "' has a zero bind quaternion");
    bone.bind_quat.normalize();
    std::int32_t n = r.count("bone vertex count", nvert);
    bone.vertex.resize(n);
    bone.weight.resize(n);
    for (auto& v : bone.vertex) {
      v = r.i32("bone vertex ids");
      if (v < 0 || v >= nvert) {
        r.at -= 4;
        r.fail("bone '" + bone.body + "': vertex id " + std::to_string(v) + " out of range");
      }
    }
    for (size_t k = 0; k < bone.weight.size(); ++k) {
      bone.weight[k] = r.f32("bone vertex weights");
      if (bone.weight[k] < 0) r.fail("bone '" + bone.body + "': negative weight");
      total[bone.vertex[k]] += bone.weight[k];
    }
    s.bones.push_back(std::move(bone));
  }
  if (r.at != bytes.size()) r.fail(std::to_string(bytes.size() - r.at) + " bytes after the last bone");
  for (int v = 0; v < nvert; ++v)
    if (!(total[v] > 0)) throw InputError(source + ": vertex " + std::to_string(v) + " has no bone weight");
  return s;
}

WeldedSkin weld(const Skin& skin) {
  WeldedSkin w;
  std::map<std::array<double, 3>, int> index;  // exact bind positions: seam copies are bitwise equal
  w.welded_of.resize(skin.vertices.size());
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const auto& p = skin.vertices[i];
    auto [it, fresh] = index.try_emplace({p.x(), p.y(), p.z()}, static_cast<int>(w.vertices.size()));
    if (fresh) w.vertices.push_back(p);
    w.welded_of[i] = it->second;
  }
  for (const auto& f : skin.faces) w.faces.push_back({w.welded_of[f[0]], w.welded_of[f[1]], w.welded_of[f[2]]});
  // Weights of a welded vertex: those of its first copy (the copies carry the same weights).
  std::vector<int> first(w.vertices.size(), -1);
  for (size_t i = 0; i < skin.vertices.size(); ++i)
    if (first[w.welded_of[i]] < 0) first[w.welded_of[i]] = static_cast<int>(i);
  std::vector<std::vector<std::pair<int, double>>> per_orig(skin.vertices.size());
  for (size_t b = 0; b < skin.bones.size(); ++b) {
    const auto& bone = skin.bones[b];
    for (size_t k = 0; k < bone.vertex.size(); ++k) per_orig[bone.vertex[k]].push_back({int(b), bone.weight[k]});
    w.bind_pos.push_back(bone.bind_pos);
    w.bind_quat.push_back(bone.bind_quat);
    w.bone_body.push_back(bone.body);
  }
  w.weights.resize(w.vertices.size());
  for (size_t v = 0; v < w.vertices.size(); ++v) {
    auto ws = per_orig[first[v]];
    double sum = 0;
    for (auto& [b, x] : ws) sum += x;
    for (auto& [b, x] : ws) x /= sum;
    w.weights[v] = std::move(ws);
  }
  return w;
}

}  // namespace ratbody::sim
