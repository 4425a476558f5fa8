// The ARAP constraints file (strict reader, writer) and the one-off file deformation behind `ratbody arap`.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>

#include "ratbody/error.hpp"
#include "ratbody/geom/arap_constraints_io.hpp"
#include "ratbody/geom/arap_file.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/atomic_file.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::geom;
using ratbody::test::error_of;
using ratbody::test::temp_path;
using ratbody::test::write_text;

TEST(ArapIo, ReadsAllFormsAndRoundTrips) {
  const Mesh m = icosphere(1, 10.0);
  const std::string p = write_text("c.txt",
                                   "# keypoints\nhard 3 0.2 0.3 0.5 1 2 3\n\nhard_vertex 7 4 5 6   # a vertex\n"
                                   "soft 5 1 0 0 7 8 9 0.5\nsoft_vertex 0 1 1 1 2\n");
  const ArapConstraintFile c = read_arap_constraints(p, m);
  ASSERT_EQ(c.constraints.hard.size(), 2u);
  ASSERT_EQ(c.constraints.soft.size(), 2u);
  EXPECT_EQ(c.constraints.hard[0].face, 3);
  EXPECT_EQ(c.targets.hard_targets.row(1), Eigen::RowVector3d(4, 5, 6));
  EXPECT_LT((surface_point_position(m.V, m.F, c.constraints.hard[1]) - m.V.row(7).transpose()).norm(), 1e-15);
  EXPECT_EQ(c.constraints.soft_weights, (std::vector<double>{0.5, 2}));
  const std::string q = temp_path("c2.txt");
  write_arap_constraints(q, c);
  const ArapConstraintFile r = read_arap_constraints(q, m);
  EXPECT_EQ(r.targets.hard_targets, c.targets.hard_targets);
  EXPECT_EQ(r.targets.soft_targets, c.targets.soft_targets);
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(r.constraints.hard[i].bary, c.constraints.hard[i].bary);
  EXPECT_EQ(r.constraints.soft_weights, c.constraints.soft_weights);
}

TEST(ArapIo, ErrorsNameFileLineAndField) {
  const Mesh m = icosphere(1, 10.0);
  struct Case {
    const char* text;
    const char* expect;
  } cases[] = {
      {"hard 3 0.2 0.3 0.5 1 2\n", "c.txt:1: hard takes 7 fields"},
      {"\nhard 3 0.2 0.3 0.5 1 2 zz\n", "c.txt:2: Z 'zz'"},
      {"hard 80 1 0 0 1 2 3\n", "c.txt:1: FACE '80'"},
      {"hard 3 0.5 0.6 0 1 2 3\n", "c.txt:1: barycentric"},
      {"soft 3 1 0 0 1 2 3 -1\n", "c.txt:1: weight"},
      {"hard_vertex 42 1 2 3\n", "c.txt:1: VERTEX '42'"},
      {"pin 3 1 0 0 1 2 3\n", "c.txt:1: unknown constraint 'pin'"},
      {"# nothing\n", "c.txt: no constraints"},
  };
  for (const auto& c : cases) {
    const std::string p = write_text("c.txt", c.text);
    const std::string e = error_of([&] { read_arap_constraints(p, m); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << e << " (expected " << c.expect << ")";
  }
}

TEST(ArapIo, DeformFileWritesTheResultAndHoldsHardConstraints) {
  const Mesh m = bar(8, 2, 2, Eigen::Vector3d(40, 10, 10));
  const std::string mesh_path = temp_path("bar.ply"), cons_path = temp_path("bar_c.txt"), out_path = temp_path("out.obj");
  write_mesh(mesh_path, m);
  ArapConstraintFile c;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (m.V(v, 0) == 0.0 || m.V(v, 0) == 40.0) {
      for (int f = 0; f < m.num_faces(); ++f) {
        int corner = -1;
        for (int k = 0; k < 3; ++k)
          if (m.F(f, k) == v) corner = k;
        if (corner < 0) continue;
        SurfacePoint p{f, Eigen::Vector3d::Zero()};
        p.bary(corner) = 1;
        c.constraints.hard.push_back(p);
        break;
      }
    }
  c.targets.hard_targets.resize(static_cast<Eigen::Index>(c.constraints.hard.size()), 3);
  for (size_t i = 0; i < c.constraints.hard.size(); ++i) {
    Eigen::RowVector3d x = surface_point_position(m.V, m.F, c.constraints.hard[i]).transpose();
    if (x(0) > 20) x(2) += 8;  // lift the far end
    c.targets.hard_targets.row(i) = x;
  }
  write_arap_constraints(cons_path, c);
  const ArapFileSummary s = arap_deform_file(mesh_path, cons_path, out_path, 10);
  EXPECT_EQ(s.vertices, m.num_vertices());
  EXPECT_LT(s.max_hard_residual, 1e-5 * s.bbox_diagonal);
  const Mesh out = read_mesh(out_path);
  EXPECT_EQ(out.F, m.F);
  EXPECT_GT(out.V.col(2).maxCoeff(), m.V.col(2).maxCoeff() + 7);
  EXPECT_FALSE(std::filesystem::exists(ratbody::temporary_path(out_path)));
  // Bad input: no output file is written.
  const std::string bad = write_text("bad.txt", "hard 0 1 0 0 1 2\n");
  std::filesystem::remove(out_path);
  EXPECT_THROW(arap_deform_file(mesh_path, bad, out_path, 10), InputError);
  EXPECT_FALSE(std::filesystem::exists(out_path));
}
