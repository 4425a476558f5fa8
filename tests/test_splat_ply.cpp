// 3DGS .ply export (splat/ply.hpp): the header viewers expect, read back equal to what was bound, covariances
// rebuilt from scales and rotations equal to the binding's, strict reading, no file left half-written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <unistd.h>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"
#include "ratbody/splat/ply.hpp"

namespace ratbody::splat {
namespace {
namespace fs = std::filesystem;

struct Scene {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  BoundGaussians g;
  Eigen::VectorXd pose;
};

Scene scene() {
  Scene s;
  s.V.resize(5, 3);
  s.V << 0, 0, 0, 20, 0, 1, 0, 15, -2, 18, 17, 3, 9, 8, 12;
  s.F.resize(4, 3);
  s.F << 0, 1, 4, 1, 3, 4, 3, 2, 4, 2, 0, 4;
  BindingInit init;
  init.per_face = 3;
  s.g = init_binding(4, 2, init);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < s.g.size(); ++i) {
    for (int c = 0; c < 4; ++c) s.g.rotation(i, c) = u(rng);
    for (int c = 0; c < 3; ++c) s.g.log_scale(i, c) = u(rng) - 1;
    s.g.offset[i] = u(rng);
    s.g.pose_weights.row(i) << u(rng), u(rng);
    s.g.opacity[i] = 2 * u(rng);
  }
  s.pose = Eigen::Vector2d(0.3, -0.2);
  return s;
}

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("ratbody_splat_ply_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

TEST(SplatPly, WritesTheStandardLayoutAndReadsItBack) {
  const Scene s = scene();
  const PlyGaussians p = ply_gaussians(s.V, s.F, s.g, s.pose);
  const fs::path dir = scratch();
  const std::string path = (dir / "frame.ply").string();
  write_gaussians_ply(path, p);
  EXPECT_FALSE(fs::exists(ratbody::temporary_path(path)));
  // The header: 17 float properties in the INRIA order, binary little-endian.
  std::ifstream in(path, std::ios::binary);
  std::string line, header;
  while (std::getline(in, line) && line != "end_header") header += line + "\n";
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex 12\n"), std::string::npos);
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                        "property float nz\nproperty float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\n"
                        "property float opacity\nproperty float scale_0\nproperty float scale_1\nproperty float scale_2\n"
                        "property float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\n"),
            std::string::npos)
      << header;
  EXPECT_EQ(fs::file_size(path), header.size() + std::string("end_header\n").size() + 12 * 17 * 4);

  const PlyGaussians r = read_gaussians_ply(path);
  ASSERT_EQ(r.size(), 12);
  const WorldGaussians w = bind(s.V, s.F, s.g, s.pose);
  EXPECT_LT((r.means - w.means).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((r.colour - w.colour).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((r.opacity - s.g.opacity).cwiseAbs().maxCoeff(), 1e-6);
  // The covariances the file's scales and rotations give are the binding's.
  const Eigen::MatrixXd covs = covariances(r);
  EXPECT_LT((covs - w.covs).cwiseAbs().maxCoeff(), 1e-5 * w.covs.cwiseAbs().maxCoeff());
  // The free-Gaussian path (eigendecomposition) gives the same covariances again.
  const PlyGaussians e = ply_gaussians(w);
  EXPECT_LT((covariances(e) - w.covs).cwiseAbs().maxCoeff(), 1e-9 * w.covs.cwiseAbs().maxCoeff());
  for (int i = 0; i < 12; ++i) {
    EXPECT_NEAR(e.rotation.row(i).norm(), 1, 1e-12);
    EXPECT_NEAR(1 / (1 + std::exp(-e.opacity[i])), w.opacity[i], 1e-9);
  }
  fs::remove_all(dir);
}

// Degree-1 SH colour: f_rest_0 … f_rest_8 right after f_dc_2 (3DGS's order), channel-major, read back; a file of a
// higher degree (15 f_rest per channel, as 3DGS's degree 3) gives its degree-1 part.
TEST(SplatPly, DegreeOneShIsWrittenAsFRestAndReadBack) {
  Scene s = scene();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  s.g.sh1.resize(s.g.size(), 9);
  for (int i = 0; i < s.g.size(); ++i)
    for (int k = 0; k < 9; ++k) s.g.sh1(i, k) = 0.3 * u(rng);
  const PlyGaussians p = ply_gaussians(s.V, s.F, s.g, s.pose);
  ASSERT_EQ(p.sh1.rows(), 12);
  const fs::path dir = scratch();
  const std::string path = (dir / "sh.ply").string();
  write_gaussians_ply(path, p);
  std::ifstream in(path, std::ios::binary);
  std::string line, header;
  while (std::getline(in, line) && line != "end_header") header += line + "\n";
  std::string rest;
  for (int j = 0; j < 9; ++j) rest += "property float f_rest_" + std::to_string(j) + "\n";
  EXPECT_NE(header.find("property float f_dc_2\n" + rest + "property float opacity\n"), std::string::npos) << header;
  EXPECT_EQ(fs::file_size(path), header.size() + std::string("end_header\n").size() + 12 * 26 * 4);
  const PlyGaussians r = read_gaussians_ply(path);
  ASSERT_EQ(r.sh1.rows(), 12);
  ASSERT_EQ(r.sh1.cols(), 9);
  EXPECT_LT((r.sh1 - s.g.sh1).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((r.colour - p.colour).cwiseAbs().maxCoeff(), 1e-6);
  // Degree 0 files have no sh1.
  Scene s0 = scene();
  write_gaussians_ply((dir / "rgb.ply").string(), ply_gaussians(s0.V, s0.F, s0.g, s0.pose));
  EXPECT_EQ(read_gaussians_ply((dir / "rgb.ply").string()).sh1.size(), 0);
  // A degree-3 layout (45 f_rest, channel c's coefficient j at f_rest_{15c + j}): one Gaussian, values = their index.
  {
    std::ostringstream h;
    h << "ply\nformat binary_little_endian 1.0\nelement vertex 1\n";
    std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
    for (int j = 0; j < 45; ++j) names.push_back("f_rest_" + std::to_string(j));
    for (const char* n : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) names.push_back(n);
    for (const auto& n : names) h << "property float " << n << "\n";
    h << "end_header\n";
    std::vector<float> body(names.size(), 0.0f);
    for (int j = 0; j < 45; ++j) body[9 + j] = float(j);
    body[9 + 45 + 4] = 1.0f;  // rot_0
    std::ofstream out((dir / "deg3.ply").string(), std::ios::binary);
    out << h.str();
    out.write(reinterpret_cast<const char*>(body.data()), std::streamsize(body.size() * 4));
  }
  const PlyGaussians d3 = read_gaussians_ply((dir / "deg3.ply").string());
  ASSERT_EQ(d3.sh1.cols(), 9);
  for (int c = 0; c < 3; ++c)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(d3.sh1(0, 3 * c + j), 15.0 * c + j) << c << " " << j;
  fs::remove_all(dir);
}

TEST(SplatPly, BadFilesNameWhatIsWrong) {
  auto expect_error = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one naming " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const Scene s = scene();
  const fs::path dir = scratch();
  const std::string good = (dir / "good.ply").string();
  write_gaussians_ply(good, ply_gaussians(s.V, s.F, s.g, s.pose));
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write = [&](const std::string& name, const std::string& content) {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  };
  const std::string truncated = write("truncated.ply", bytes.substr(0, bytes.size() - 10));
  expect_error([&] { read_gaussians_ply(truncated); }, "12 Gaussians announced");
  std::string no_rot = bytes;
  no_rot.replace(no_rot.find("rot_3"), 5, "rot_x");
  const std::string p2 = write("norot.ply", no_rot);
  expect_error([&] { read_gaussians_ply(p2); }, "rot_3");
  const std::string p3 = write("ascii.ply", "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  expect_error([&] { read_gaussians_ply(p3); }, "ascii");
  expect_error([&] { read_gaussians_ply((dir / "absent.ply").string()); }, "absent.ply");
  std::string few_rest = bytes;  // 2 f_rest: not 3 per channel
  few_rest.replace(few_rest.find("nx"), 2, "f_rest_0"), few_rest.replace(few_rest.find("ny"), 2, "f_rest_1");
  const std::string p4 = write("fewrest.ply", few_rest);
  expect_error([&] { read_gaussians_ply(p4); }, "not 3 per channel");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ratbody::splat
