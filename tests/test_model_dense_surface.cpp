// The whole surface per frame (model/dense_surface.hpp) on simulated frames: S̃'s point places land on the
// predicted points and its keypoint places on the observed keypoints (the head and paws, which no point holds);
// a missing keypoint pulls nothing.
#include <gtest/gtest.h>

#include <set>

#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/frames.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/sim/simulate.hpp"
#include "support/files.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {

TEST(ModelDenseSurface, follows_the_points_and_the_observed_keypoints_and_ignores_missing_ones) {
  sim::SimulateOptions so;
  so.out = test::temp_path("dense_small");
  so.frames = 40;
  sim::simulate(so);
  const data::Dataset d = data::read_dataset(so.out);
  const auto all = model::dataset_frames(d);
  const auto frames = model::frames_in(all, d.splits.at("D1-a").train, true);
  ASSERT_GE(frames.size(), 4u);
  const model::CanonicalModel cm =
      model::build_canonical(d, all, geom::read_mesh(so.out + "/canonical.ply"), {frames.front().individual});
  auto be = test::vk_backend();
  model::ModelConfig config;
  config.network.d = 16, config.network.heads = 2, config.network.hidden = 32;
  config.network.encoder_layers = config.network.decoder_layers = 1;
  model::RatBodyFormer m(*be, cm, config);  // untrained: the prediction is the ARAP initial guess
  auto prepared = m.prepare(frames);
  const auto points = m.predict_world(prepared);
  const auto surfaces = model::dense_surfaces(cm, prepared, points);
  ASSERT_EQ(surfaces.size(), prepared.size());

  // Mean distance (mm) of a surface's places to their targets: the points, and each keypoint over the frames.
  auto place = [&](const Eigen::MatrixXd& V, const geom::SurfacePoint& p) {
    return geom::surface_point_position(V, cm.surface.F, p);
  };
  std::vector<double> keypoint_mm(cm.K(), 0.0);
  double point_mm = 0;
  for (size_t i = 0; i < prepared.size(); ++i) {
    ASSERT_TRUE(surfaces[i].allFinite());
    for (int j = 0; j < cm.N(); ++j) point_mm += (place(surfaces[i], cm.point_places[j]) - points[i].row(j).transpose()).norm();
    const Eigen::MatrixXd world_keypoints = prepared[i].transform.to_world(prepared[i].keypoints);
    for (int k = 0; k < cm.K(); ++k)
      keypoint_mm[k] += (place(surfaces[i], cm.keypoint_places[k]) - world_keypoints.row(k).transpose()).norm() / prepared.size();
  }
  point_mm /= double(prepared.size() * cm.N());
  std::printf("dense surface: points %.2f mm from their places; keypoints:", point_mm);
  for (int k = 0; k < cm.K(); ++k) std::printf(" %s %.2f", cm.keypoint_names[k].c_str(), keypoint_mm[k]);
  std::printf(" mm\n");
  EXPECT_LT(point_mm, 0.5);
  for (int k = 0; k < cm.K(); ++k) EXPECT_LT(keypoint_mm[k], 1.0) << cm.keypoint_names[k];

  // The nose missing, its coordinates garbage: the surface does not go after them, and the head still follows
  // the eyes and ears.
  int nose = -1;
  for (int k = 0; k < cm.K(); ++k)
    if (cm.keypoint_names[k] == "nose") nose = k;
  ASSERT_GE(nose, 0);
  auto without = prepared;
  for (auto& p : without) p.observed[nose] = false, p.keypoints.row(nose) = Eigen::RowVector3d::Constant(1e3);
  const auto surfaces_without = model::dense_surfaces(cm, without, points);
  for (size_t i = 0; i < without.size(); ++i) {
    ASSERT_TRUE(surfaces_without[i].allFinite());
    const Eigen::MatrixXd world_keypoints = prepared[i].transform.to_world(prepared[i].keypoints);
    EXPECT_LT((place(surfaces_without[i], cm.keypoint_places[nose]) - world_keypoints.row(nose).transpose()).norm(), 15.0)
        << "frame " << prepared[i].frame << ": the nose's place stays with the rest of the head";
    EXPECT_GT((surfaces_without[i] - surfaces[i]).cwiseAbs().maxCoeff(), 1e-6) << "another solve, without the nose";
  }
}

}  // namespace
}  // namespace ratbody
