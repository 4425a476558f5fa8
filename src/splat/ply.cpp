// 3DGS .ply export and import (include/ratbody/splat/ply.hpp).
#include "ratbody/splat/ply.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"

namespace ratbody::splat {
namespace {

const char* const kProps[] = {"x",      "y",      "z",       "nx",      "ny",      "nz",
                              "f_dc_0", "f_dc_1", "f_dc_2",  "opacity", "scale_0", "scale_1",
                              "scale_2", "rot_0", "rot_1",   "rot_2",   "rot_3"};
constexpr int kNumProps = 17;

Eigen::Vector4d quaternion_of(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return {q.w(), q.x(), q.y(), q.z()};
}

Eigen::Matrix3d matrix_of(const Eigen::Vector4d& wxyz) {
  Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  return q.normalized().toRotationMatrix();
}

}  // namespace

PlyGaussians ply_gaussians(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                           const Eigen::VectorXd& pose) {
  const WorldGaussians w = bind(V, F, g, pose);  // validates; the means, opacities and colours
  const FaceFrames ff = face_frames(V, F);
  PlyGaussians p;
  const int n = g.size();
  p.means = w.means;
  p.colour = w.colour;
  p.sh1 = w.sh1;
  p.opacity = g.opacity;
  p.log_scale.resize(n, 3);
  p.rotation.resize(n, 4);
  for (int i = 0; i < n; ++i) {
    const int f = g.face[i];
    Eigen::Matrix3d Ff;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Ff(r, c) = ff.frames(f, 3 * r + c);
    const Eigen::Vector4d q = g.rotation.row(i).transpose();
    p.rotation.row(i) = quaternion_of(Ff * matrix_of(q)).transpose();
    p.log_scale.row(i) = (g.log_scale.row(i).array() + std::log(ff.size[f])).matrix();
  }
  return p;
}

PlyGaussians ply_gaussians(const WorldGaussians& w) {
  const int n = w.size();
  PlyGaussians p;
  p.means = w.means;
  p.colour = w.colour;
  p.sh1 = w.sh1;
  p.opacity.resize(n);
  p.log_scale.resize(n, 3);
  p.rotation.resize(n, 4);
  for (int i = 0; i < n; ++i) {
    const double a = std::clamp(w.opacity[i], 1e-7, 1 - 1e-7);
    p.opacity[i] = std::log(a / (1 - a));
    const auto& c = w.covs.row(i);
    Eigen::Matrix3d S;
    S << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    Eigen::Matrix3d R = es.eigenvectors();
    if (R.determinant() < 0) R.col(2) *= -1;
    for (int k = 0; k < 3; ++k) p.log_scale(i, k) = std::log(std::max(std::sqrt(std::max(es.eigenvalues()[k], 0.0)), 1e-6));
    p.rotation.row(i) = quaternion_of(R).transpose();
  }
  return p;
}

Eigen::MatrixXd covariances(const PlyGaussians& g) {
  Eigen::MatrixXd out(g.size(), 6);
  for (int i = 0; i < g.size(); ++i) {
    const Eigen::Matrix3d R = matrix_of(g.rotation.row(i).transpose());
    const Eigen::Vector3d s = g.log_scale.row(i).array().exp();
    const Eigen::Matrix3d S = R * s.array().square().matrix().asDiagonal() * R.transpose();
    out.row(i) << S(0, 0), S(0, 1), S(0, 2), S(1, 1), S(1, 2), S(2, 2);
  }
  return out;
}

void write_gaussians_ply(const std::string& path, const PlyGaussians& g) {
  const int n = g.size();
  if (g.log_scale.rows() != n || g.rotation.rows() != n || g.opacity.rows() != n || g.colour.rows() != n ||
      g.means.cols() != 3 || g.log_scale.cols() != 3 || g.rotation.cols() != 4 || g.colour.cols() != 3)
    throw InputError(path + ": the Gaussians' fields disagree in size");
  const bool sh = g.sh1.size() > 0 || g.sh1.cols() > 0;
  if (sh && (g.sh1.rows() != n || g.sh1.cols() != 9)) throw InputError(path + ": the Gaussians' sh1 is not n x 9");
  const int rest = sh ? 9 : 0, stride = kNumProps + rest;
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment ratbody GaussianRat, world mm\nelement vertex " << n << "\n";
  for (int k = 0; k < kNumProps; ++k) {
    h << "property float " << kProps[k] << "\n";
    if (k == 8)  // 3DGS's order: f_rest after f_dc
      for (int j = 0; j < rest; ++j) h << "property float f_rest_" << j << "\n";
  }
  h << "end_header\n";
  std::vector<float> body(size_t(n) * stride);
  for (int i = 0; i < n; ++i) {
    float* r = &body[size_t(i) * stride];
    for (int c = 0; c < 3; ++c) r[c] = float(g.means(i, c));
    r[3] = r[4] = r[5] = 0;
    for (int c = 0; c < 3; ++c) r[6 + c] = float((g.colour(i, c) - 0.5) / kShC0);
    for (int j = 0; j < rest; ++j) r[9 + j] = float(g.sh1(i, j));
    r += rest;
    r[9] = float(g.opacity[i]);
    for (int c = 0; c < 3; ++c) r[10 + c] = float(g.log_scale(i, c));
    for (int c = 0; c < 4; ++c) r[13 + c] = float(g.rotation(i, c));
  }
  static_assert(std::endian::native == std::endian::little, "the .ply writer assumes a little-endian host");
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  const std::string head = h.str();
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(head.data(), static_cast<std::streamsize>(head.size()));
    out.write(reinterpret_cast<const char*>(body.data()), static_cast<std::streamsize>(body.size() * sizeof(float)));
  });
}

PlyGaussians read_gaussians_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot be opened");
  std::string line;
  auto next = [&](const char* what) {
    if (!std::getline(in, line)) throw InputError(path + ": header ends before " + std::string(what));
    if (!line.empty() && line.back() == '\r') line.pop_back();
  };
  next("'ply'");
  if (line != "ply") throw InputError(path + ": not a .ply file (no 'ply' line)");
  long n = -1;
  std::vector<std::string> props;
  bool in_vertex = false, format_ok = false;
  for (int lines = 0;; ++lines) {
    if (lines > 10000) throw InputError(path + ": header too long");
    next("end_header");
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info" || key.empty()) continue;
    if (key == "format") {
      std::string f, v;
      ls >> f >> v;
      if (f != "binary_little_endian") throw InputError(path + ": format " + f + " (binary_little_endian expected)");
      format_ok = true;
    } else if (key == "element") {
      std::string name;
      long count = -1;
      ls >> name >> count;
      if (name == "vertex") {
        if (count < 0) throw InputError(path + ": element vertex has no count");
        n = count, in_vertex = true;
      } else {
        if (n >= 0 && count != 0) throw InputError(path + ": element " + name + " after vertex is not supported");
        in_vertex = false;
      }
    } else if (key == "property") {
      std::string type, name;
      ls >> type >> name;
      if (!in_vertex) throw InputError(path + ": property " + name + " outside the vertex element");
      if (type != "float" && type != "float32") throw InputError(path + ": property " + name + " is " + type + " (float expected)");
      props.push_back(name);
    } else {
      throw InputError(path + ": unknown header line '" + line + "'");
    }
  }
  if (!format_ok) throw InputError(path + ": no format line");
  if (n < 0) throw InputError(path + ": no vertex element");
  std::map<std::string, int> col;
  for (size_t i = 0; i < props.size(); ++i) col[props[i]] = static_cast<int>(i);
  for (const char* p : kProps)
    if (!col.count(p) && std::string(p)[0] != 'n') throw InputError(path + ": no property " + std::string(p));
  int rest = 0;
  while (col.count("f_rest_" + std::to_string(rest))) ++rest;
  {
    int named = 0;
    for (const auto& [name, c] : col) named += name.rfind("f_rest_", 0) == 0;
    if (named != rest) throw InputError(path + ": the f_rest_* properties are not numbered 0 to " + std::to_string(named - 1));
  }
  if (rest % 3 != 0) throw InputError(path + ": " + std::to_string(rest) + " f_rest_* properties, not 3 per channel");
  if (rest > 0 && rest < 9) throw InputError(path + ": " + std::to_string(rest) + " f_rest_* properties (degree 1 needs 9)");
  const size_t stride = props.size();
  std::vector<float> body(size_t(n) * stride);
  in.read(reinterpret_cast<char*>(body.data()), static_cast<std::streamsize>(body.size() * sizeof(float)));
  if (in.gcount() != static_cast<std::streamsize>(body.size() * sizeof(float)))
    throw InputError(path + ": " + std::to_string(n) + " Gaussians announced, the data ends after " +
                     std::to_string(in.gcount() / (sizeof(float) * stride)));
  if (in.peek() != std::char_traits<char>::eof()) throw InputError(path + ": bytes after the vertex data");
  PlyGaussians g;
  g.means.resize(n, 3);
  g.colour.resize(n, 3);
  g.opacity.resize(n);
  g.log_scale.resize(n, 3);
  g.rotation.resize(n, 4);
  if (rest > 0) g.sh1.resize(n, 9);
  const int per_channel = rest / 3;
  auto at = [&](long i, const char* p) {
    const float v = body[size_t(i) * stride + col.at(p)];
    if (!std::isfinite(v)) throw InputError(path + ": Gaussian " + std::to_string(i) + ": " + p + " is not finite");
    return double(v);
  };
  for (long i = 0; i < n; ++i) {
    g.means.row(i) << at(i, "x"), at(i, "y"), at(i, "z");
    g.colour.row(i) << at(i, "f_dc_0") * kShC0 + 0.5, at(i, "f_dc_1") * kShC0 + 0.5, at(i, "f_dc_2") * kShC0 + 0.5;
    for (int c = 0; c < 3 && rest > 0; ++c)
      for (int j = 0; j < 3; ++j) g.sh1(i, 3 * c + j) = at(i, ("f_rest_" + std::to_string(c * per_channel + j)).c_str());
    g.opacity[i] = at(i, "opacity");
    g.log_scale.row(i) << at(i, "scale_0"), at(i, "scale_1"), at(i, "scale_2");
    g.rotation.row(i) << at(i, "rot_0"), at(i, "rot_1"), at(i, "rot_2"), at(i, "rot_3");
    const double qn = g.rotation.row(i).norm();
    if (!(qn > 0)) throw InputError(path + ": Gaussian " + std::to_string(i) + ": rotation is zero");
    g.rotation.row(i) /= qn;
  }
  return g;
}

}  // namespace ratbody::splat
