// The software mesh renderer behind the pictures in docs/.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>
#include <cstdio>

#include "ratbody/error.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/geom/render_mesh.hpp"
#include "ratbody/atomic_file.hpp"
#include "sim/assets.hpp"
#include "sim/skin.hpp"

using namespace ratbody;
using namespace ratbody::geom;

TEST(GeomRender, SphereSilhouetteIsADiscOfTheExpectedArea) {
  const Mesh m = icosphere(4, 7.0);
  RenderView view;
  view.width = view.height = 200;
  view.margin = 0.1;
  const Image img = render_mesh(m, Eigen::MatrixXd::Constant(m.num_vertices(), 3, 1.0) * 0.5, view);
  ASSERT_EQ(img.rgb.size(), 200u * 200u * 3u);
  int covered = 0;
  for (size_t k = 0; k < img.rgb.size(); k += 3) covered += img.rgb[k] != 255;
  const double radius_px = 0.8 * 100;  // (1 − 2·margin) of half the image
  EXPECT_NEAR(covered, 3.14159265 * radius_px * radius_px, 0.02 * covered);
  // Facing the viewer the shade is brightest: the centre pixel is 0.5 · 255 · (0.35 + 0.65).
  EXPECT_NEAR(img.rgb[3 * (100 * 200 + 100)], 128, 2);
  EXPECT_EQ(img.rgb[0], 255);  // background corner
}

TEST(GeomRender, ColoursFollowTheFunctionAndPngIsWritten) {
  const Mesh m = bar(8, 2, 2, Eigen::Vector3d(40, 10, 10));
  const Eigen::VectorXd f = m.V.col(0).array() - 20;  // negative left, positive right
  const Eigen::MatrixXd c = diverging_colors(f);
  RenderView view;
  view.pitch_deg = 20;
  const Image img = render_mesh(m, c, view);
  const int y = view.height / 2;
  const uint8_t* left = &img.rgb[3 * (y * view.width + view.width / 6)];
  const uint8_t* right = &img.rgb[3 * (y * view.width + 5 * view.width / 6)];
  EXPECT_GT(left[2], left[0]);   // bluish
  EXPECT_GT(right[0], right[2]);  // reddish
  const std::string path = (std::filesystem::temp_directory_path() / "ratbody_test_geom_render.png").string();
  write_png(path, {img, img});
  std::ifstream is(path, std::ios::binary);
  char sig[8] = {};
  is.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_FALSE(std::filesystem::exists(ratbody::temporary_path(path)));
  std::filesystem::remove(path);
  EXPECT_THROW(render_mesh(m, Eigen::MatrixXd::Zero(3, 3), view), InputError);
}

// The pictures in docs/ (not run by default; it writes into docs/):
//   build-geom/tests/test_geom_render --gtest_also_run_disabled_tests --gtest_filter='*Pictures*'
// The welded dm_control rat skin comes from the simulator's reader (src/sim/skin.hpp), in mm.
TEST(GeomRender, DISABLED_WriteDocsPictures) {
  const sim::WeldedSkin w = sim::weld(sim::read_skn(sim::rodent_skin(), "rodent_walker_skin.skn"));
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(w.vertices.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(w.faces.size()), 3);
  for (size_t i = 0; i < w.vertices.size(); ++i) m.V.row(i) = 1000.0 * w.vertices[i].transpose();
  for (size_t f = 0; f < w.faces.size(); ++f) m.F.row(f) << w.faces[f][0], w.faces[f][1], w.faces[f][2];
  ASSERT_EQ(m.num_vertices(), 5376);
  const LaplaceBeltramiBasis lb = laplace_beltrami_basis(m, 32);
  RenderView side;
  side.width = 420;
  side.height = 240;
  side.pitch_deg = 15;
  side.yaw_deg = -20;
  std::vector<Image> panels;
  for (int i = 1; i <= 3; ++i) panels.push_back(render_mesh(m, diverging_colors(lb.eigenvectors.col(i)), side));
  const std::string docs = std::string(RATBODY_SOURCE_DIR) + "/docs/";
  write_png(docs + "geometry_eigenfunctions.png", panels);

  // Ten keypoints: the surface points nearest to anatomical places of the bind pose (mm): nose, eyes, ears,
  // front paws, back paws, tail base. Rearing: the first seven turn nose-up by 60° about the hip axis.
  const std::vector<Eigen::Vector3d> anat = {{160, 0, 80},     {128, 12, 96},    {128, -12, 96}, {100, 18, 108},
                                             {100, -18, 108},  {88.8, 43, 1.4},  {88.8, -43, 1.4}, {-43, 41, 1},
                                             {-43, -41, 1},    {-62, 0, 72}};
  const ClosestPointTree tree(m);
  ArapConstraints cons;
  Eigen::MatrixXd kp(10, 3), target(10, 3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-60 * 3.14159265358979 / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d pivot(-40, 0, 70);
  for (int k = 0; k < 10; ++k) {
    const ClosestPoint cp = tree.query(anat[k]);
    cons.hard.push_back(cp.where);
    kp.row(k) = cp.position.transpose();
    target.row(k) = (k <= 6 ? Eigen::Vector3d(R * (cp.position - pivot) + pivot) : cp.position).transpose();
  }
  const Eigen::MatrixXd U = Arap(m, cons).solve(ArapFrame{target, {}}, 30);
  RenderView view = side;
  view.height = 300;
  view.yaw_deg = -25;
  const Eigen::MatrixXd colors = diverging_colors(lb.eigenvectors.col(1));
  auto dots = [&](Image& img, const Eigen::MatrixXd& V, const Eigen::MatrixXd& pts) {  // the renderer's projection
    const double pi = 3.14159265358979323846;
    const Eigen::Matrix3d Rv = (Eigen::AngleAxisd(view.pitch_deg * pi / 180, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(view.yaw_deg * pi / 180, Eigen::Vector3d::UnitZ())).toRotationMatrix();
    const Eigen::RowVector3d c = 0.5 * (V.colwise().maxCoeff() + V.colwise().minCoeff());
    const Eigen::MatrixXd P = (V.rowwise() - c) * Rv.transpose();
    const double s = (1 - 2 * view.margin) * std::min(view.width / (2 * P.col(0).cwiseAbs().maxCoeff()),
                                                      view.height / (2 * P.col(2).cwiseAbs().maxCoeff()));
    for (Eigen::Index k = 0; k < pts.rows(); ++k) {
      const Eigen::RowVector3d q = (pts.row(k) - c) * Rv.transpose();
      const int x = static_cast<int>(std::lround(0.5 * view.width + s * q(0))), y = static_cast<int>(std::lround(0.5 * view.height - s * q(2)));
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx)
          if (x + dx >= 0 && y + dy >= 0 && x + dx < img.width && y + dy < img.height && dx * dx + dy * dy <= 9) {
            uint8_t* p = &img.rgb[3 * ((y + dy) * img.width + x + dx)];
            p[0] = 20, p[1] = 160, p[2] = 20;
          }
    }
  };
  Image rest = render_mesh(m, colors, view), posed = render_mesh(Mesh{U, m.F}, colors, view);
  dots(rest, m.V, kp);
  dots(posed, U, target);
  write_png(docs + "geometry_arap_rearing.png", {rest, posed});
  std::printf("wrote %sgeometry_eigenfunctions.png and %sgeometry_arap_rearing.png\n", docs.c_str(), docs.c_str());
}
