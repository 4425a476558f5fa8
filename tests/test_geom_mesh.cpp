// Meshes: OBJ/PLY read and write (and their errors), welding, generators, cotangent Laplacian, mass matrix,
// closest points.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "ratbody/error.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/cotmatrix.hpp"
#include "ratbody/geom/massmatrix.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/geom/weld.hpp"
#include "ratbody/atomic_file.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::geom;
using ratbody::test::error_of;
using ratbody::test::temp_path;
using ratbody::test::write_text;

namespace {

int euler_characteristic(const Mesh& m) {
  std::set<std::pair<int, int>> edges;
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) edges.insert(std::minmax(m.F(f, c), m.F(f, (c + 1) % 3)));
  return m.num_vertices() - static_cast<int>(edges.size()) + m.num_faces();
}

// Σ_f of the signed volume of (0, a, b, c): positive for a closed outward-facing surface.
double signed_volume(const Mesh& m) {
  double v = 0;
  for (int f = 0; f < m.num_faces(); ++f)
    v += Eigen::Vector3d(m.V.row(m.F(f, 0))).dot(Eigen::Vector3d(m.V.row(m.F(f, 1))).cross(Eigen::Vector3d(m.V.row(m.F(f, 2))))) / 6;
  return v;
}

}  // namespace

TEST(GeomMesh, IcosphereCountsClosedOutward) {
  for (int s = 0; s <= 3; ++s) {
    const Mesh m = icosphere(s, 2.0);
    EXPECT_EQ(m.num_vertices(), 10 * (1 << (2 * s)) + 2);
    EXPECT_EQ(m.num_faces(), 20 * (1 << (2 * s)));
    EXPECT_EQ(euler_characteristic(m), 2);
    EXPECT_NEAR(m.V.rowwise().norm().maxCoeff(), 2.0, 1e-12);
    EXPECT_GT(signed_volume(m), 0);
  }
}

TEST(GeomMesh, BarIsClosedOutwardWithBoxVolumeAndArea) {
  const Mesh m = bar(8, 2, 3, Eigen::Vector3d(40, 10, 15));
  EXPECT_EQ(m.num_vertices(), 2 * (9 * 3 + 9 * 4 + 3 * 4) - 4 * (9 + 3 + 4) + 8);  // 6 grids minus shared edges
  EXPECT_EQ(euler_characteristic(m), 2);
  EXPECT_NEAR(signed_volume(m), 40 * 10 * 15, 1e-9);
  EXPECT_NEAR(surface_area(m), 2 * (40 * 10 + 40 * 15 + 10 * 15), 1e-9);
}

TEST(GeomMesh, ObjAndPlyRoundTripExactly) {
  Mesh m = icosphere(2, 3.0);
  m.V.col(0) *= 1.0 / 3.0;  // non-representable decimals
  for (const char* name : {"rt.obj", "rt.ply"}) {
    const std::string p = temp_path(name);
    write_mesh(p, m);
    EXPECT_FALSE(std::filesystem::exists(ratbody::temporary_path(p)));
    const Mesh r = read_mesh(p);
    EXPECT_EQ(r.V, m.V) << name;
    EXPECT_EQ(r.F, m.F) << name;
  }
}

TEST(GeomMesh, ObjReaderFormsAndPolygons) {
  const std::string p = write_text("forms.obj",
                                   "# a unit square and a triangle\nmtllib x.mtl\no sq\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                   "vt 0 0\nvn 0 0 1\ns off\nf 1/1/1 2/1/1 3//1 4\nv 0 0 1\nf -1 1 2\n");
  const Mesh m = read_obj(p);
  EXPECT_EQ(m.num_vertices(), 5);
  ASSERT_EQ(m.num_faces(), 3);  // quad fanned into two, plus one
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(m.F.row(2), Eigen::RowVector3i(4, 0, 1));
}

TEST(GeomMesh, ObjErrorsNameFileAndLine) {
  const std::string bad_num = write_text("badnum.obj", "v 0 0 0\nv 1 x 0\n");
  EXPECT_NE(error_of([&] { read_obj(bad_num); }).find("badnum.obj:2:"), std::string::npos);
  const std::string bad_idx = write_text("badidx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n");
  const std::string e = error_of([&] { read_obj(bad_idx); });
  EXPECT_NE(e.find("badidx.obj:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  const std::string bad_kw = write_text("badkw.obj", "v 0 0 0\ncurv 0 1\n");
  EXPECT_NE(error_of([&] { read_obj(bad_kw); }).find("badkw.obj:2:"), std::string::npos);
  const std::string rep = write_text("rep.obj", "v 0 0 0\nv 1 0 0\nf 1 2 1\n");
  EXPECT_NE(error_of([&] { read_obj(rep); }).find("rep.obj:3:"), std::string::npos);
  EXPECT_NE(error_of([&] { read_mesh(temp_path("missing.obj")); }).find("missing.obj"), std::string::npos);
  EXPECT_NE(error_of([&] { read_mesh(temp_path("mesh.stl")); }).find(".stl"), std::string::npos);
}

TEST(GeomMesh, PlyAsciiWithExtraPropertiesAndElements) {
  const std::string p = write_text("a.ply",
                                   "ply\nformat ascii 1.0\ncomment hi\nelement vertex 4\nproperty float x\nproperty float y\n"
                                   "property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\n"
                                   "property int flags\nelement edge 1\nproperty int v1\nproperty int v2\nend_header\n"
                                   "0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n4 0 1 2 3 7\n0 1\n");
  const Mesh m = read_ply(p);
  EXPECT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.V(2, 1), 1.0);
}

TEST(GeomMesh, PlyErrorsNameFileAndElement) {
  const std::string trunc = write_text("trunc.ply",
                                       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                       "0 0 0\n1 0 0\n");
  std::string e = error_of([&] { read_ply(trunc); });
  EXPECT_NE(e.find("trunc.ply:element vertex 2"), std::string::npos) << e;
  const std::string idx = write_text("idx.ply",
                                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
  e = error_of([&] { read_ply(idx); });
  EXPECT_NE(e.find("idx.ply:element face 0"), std::string::npos) << e;
  const std::string hdr = write_text("hdr.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float32x\nend_header\n");
  e = error_of([&] { read_ply(hdr); });
  EXPECT_NE(e.find("hdr.ply:4:"), std::string::npos) << e;
  // Binary file cut short.
  const std::string full = temp_path("cut.ply");
  write_ply(full, icosphere(1));
  std::filesystem::resize_file(full, std::filesystem::file_size(full) - 5);
  e = error_of([&] { read_ply(full); });
  EXPECT_NE(e.find("cut.ply:element face 79"), std::string::npos) << e;
}

TEST(GeomMesh, WeldMergesDuplicatesAndDropsDegenerateFaces) {
  // Two triangles of a square given with their own copies of the shared diagonal, plus a nearly equal vertex.
  Mesh m;
  m.V.resize(7, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0, 0, 1, 1e-12;
  m.F.resize(3, 3);
  m.F << 0, 1, 2, 3, 2, 5, 5, 6, 3;
  const WeldResult exact = remove_duplicate_vertices(m);
  EXPECT_EQ(exact.mesh.num_vertices(), 5);
  EXPECT_EQ(exact.old_to_new, (std::vector<int>{0, 1, 2, 0, 2, 3, 4}));
  EXPECT_EQ(exact.dropped_faces, 0);
  const WeldResult tol = remove_duplicate_vertices(m, 1e-9);
  EXPECT_EQ(tol.mesh.num_vertices(), 4);
  EXPECT_EQ(tol.dropped_faces, 1);  // face (5, 6, 3) collapsed
  EXPECT_EQ(tol.mesh.num_faces(), 2);
}

TEST(GeomMesh, CotmatrixSymmetricRowsSumToZeroNegativeSemidefinite) {
  for (const Mesh& m : {icosphere(2, 5.0), bar(6, 2, 2, Eigen::Vector3d(30, 8, 8))}) {
    const Eigen::SparseMatrix<double> L = cotmatrix(m);
    EXPECT_LT((L - Eigen::SparseMatrix<double>(L.transpose())).norm(), 1e-12 * L.norm());
    EXPECT_LT((L * Eigen::VectorXd::Ones(m.num_vertices())).cwiseAbs().maxCoeff(), 1e-12 * L.norm());
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    for (int t = 0; t < 5; ++t) {
      Eigen::VectorXd u(m.num_vertices());
      for (auto& x : u) x = g(rng);
      EXPECT_LE(u.dot(L * u), 1e-9);
    }
  }
}

TEST(GeomMesh, CotmatrixDirichletEnergyOfLinearFunctionOnBar) {
  // On a flat face, ∇_S(a·x) = a − (a·n)n, so −uᵀLu = Σ_sides area × (|a|² − (a·n)²) exactly.
  const Eigen::Vector3d size(30, 8, 12), a(0.3, -0.2, 0.5);
  const Mesh m = bar(6, 2, 3, size);
  const Eigen::VectorXd u = m.V * a;
  const double energy = -u.dot(cotmatrix(m) * u);
  double expected = 0;
  for (int ax = 0; ax < 3; ++ax) {
    const double side_area = size.prod() / size(ax);
    expected += 2 * side_area * (a.squaredNorm() - a(ax) * a(ax));
  }
  EXPECT_NEAR(energy, expected, 1e-9 * expected);
}

TEST(GeomMesh, MassMatrixDiagonalPositiveTotalIsArea) {
  for (const Mesh& m : {icosphere(3, 5.0), bar(5, 1, 2, Eigen::Vector3d(30, 3, 8))}) {
    const Eigen::SparseMatrix<double> M = massmatrix(m);
    EXPECT_EQ(M.nonZeros(), m.num_vertices());
    EXPECT_GT(M.diagonal().minCoeff(), 0);
    EXPECT_NEAR(M.diagonal().sum(), surface_area(m), 1e-10 * surface_area(m));
  }
  // An obtuse triangle: the obtuse corner gets half the area.
  Mesh t;
  t.V.resize(3, 3);
  t.V << 0, 0, 0, 10, 0, 0, 5, 1, 0;
  t.F.resize(1, 3);
  t.F << 0, 1, 2;
  const Eigen::VectorXd d = massmatrix(t).diagonal();
  EXPECT_NEAR(d(2), 2.5, 1e-12);
  EXPECT_NEAR(d(0), 1.25, 1e-12);
  EXPECT_NEAR(d(1), 1.25, 1e-12);
}

TEST(GeomMesh, ClosestPointFaceAndBarycentric) {
  const Mesh m = icosphere(3, 10.0);
  const ClosestPointTree tree(m);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 200; ++t) {
    // A point on a random face, pushed out along the normal: its closest point is itself on that face.
    const int f = static_cast<int>(u(rng) * m.num_faces()) % m.num_faces();
    double b1 = u(rng), b2 = u(rng);
    if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
    SurfacePoint sp{f, Eigen::Vector3d(1 - b1 - b2, b1, b2)};
    const Eigen::Vector3d p = surface_point_position(m.V, m.F, sp);
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const ClosestPoint cp = tree.query(Eigen::Vector3d(p + 0.05 * n));
    EXPECT_NEAR(cp.distance, 0.05, 1e-9);
    EXPECT_LT((cp.position - p).norm(), 1e-9);
    EXPECT_LT((surface_point_position(m.V, m.F, cp.where) - cp.position).norm(), 1e-12);
    EXPECT_NEAR(cp.where.bary.sum(), 1.0, 1e-12);
    EXPECT_GE(cp.where.bary.minCoeff(), -1e-12);
  }
  // Far away: brute force over all faces agrees.
  for (int t = 0; t < 50; ++t) {
    const Eigen::Vector3d q(40 * u(rng) - 20, 40 * u(rng) - 20, 40 * u(rng) - 20);
    double best = 1e300;
    for (int f = 0; f < m.num_faces(); ++f) {
      SurfacePoint sp{f, closest_point_barycentric(q, m.V.row(m.F(f, 0)), m.V.row(m.F(f, 1)), m.V.row(m.F(f, 2)))};
      best = std::min(best, (surface_point_position(m.V, m.F, sp) - q).norm());
    }
    EXPECT_NEAR(tree.query(q).distance, best, 1e-9);
  }
}
