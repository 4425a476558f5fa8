// The whole surface per frame (model/dense_surface.hpp) on simulated frames: S̃'s point places land on the
// predicted points and its keypoint places on the observed keypoints (the head and paws, which no point holds);
// a missing keypoint pulls nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/frames.hpp"
#include "ratbody/model/surface_landmarks.hpp"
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

// A small trained-free model on simulated frames, shared by the tests below.
struct DenseFixture {
  data::Dataset d;
  model::CanonicalModel cm;
  std::vector<model::PreparedFrame> prepared;
  std::vector<Eigen::MatrixXd> points;
};

const DenseFixture& dense_fixture() {
  static const DenseFixture fx = [] {
    sim::SimulateOptions so;
    so.out = test::temp_path("dense_bounds");
    so.frames = 24;
    sim::simulate(so);
    DenseFixture f;
    f.d = data::read_dataset(so.out);
    const auto all = model::dataset_frames(f.d);
    const auto frames = model::frames_in(all, f.d.splits.at("D1-a").train, true);
    f.cm = model::build_canonical(f.d, all, geom::read_mesh(so.out + "/canonical.ply"), {frames.front().individual});
    auto be = test::vk_backend();
    model::ModelConfig config;
    config.network.d = 16, config.network.heads = 2, config.network.hidden = 32;
    config.network.encoder_layers = config.network.decoder_layers = 1;
    model::RatBodyFormer m(*be, f.cm, config);
    f.prepared = m.prepare(frames);
    if (f.prepared.size() > 6) f.prepared.resize(6);
    f.points = m.predict_world(f.prepared);
    return f;
  }();
  return fx;
}

TEST(ModelDenseSurface, without_bounds_the_options_give_the_same_surfaces) {
  const auto& fx = dense_fixture();
  const auto plain = model::dense_surfaces(fx.cm, fx.prepared, fx.points);
  const auto bounded = model::dense_surfaces(fx.cm, fx.prepared, fx.points, model::DenseSurfaceOptions{});
  ASSERT_EQ(plain.size(), bounded.size());
  for (size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(plain[i], bounded[i].vertices);
    EXPECT_EQ(bounded[i].below_floor, 0);
    EXPECT_TRUE(std::isnan(bounded[i].floor_mm));
  }
}

TEST(ModelDenseSurface, a_floor_holds_the_vertices_that_went_through_it) {
  const auto& fx = dense_fixture();
  const auto plain = model::dense_surfaces(fx.cm, fx.prepared, fx.points);
  // A floor 8 mm above each frame's lowest vertex: the lower body goes through it.
  for (size_t i = 0; i < fx.prepared.size(); ++i) {
    model::DenseSurfaceOptions o;
    o.floor.source = model::FloorBound::Source::stated;
    o.floor.z_mm = plain[i].col(2).minCoeff() + 8.0;
    o.floor.margin_mm = 1.0;
    const auto one = std::vector<model::PreparedFrame>{fx.prepared[i]};
    const auto b = model::dense_surfaces(fx.cm, one, {fx.points[i]}, o)[0];
    int below_before = 0;
    for (Eigen::Index v = 0; v < plain[i].rows(); ++v) below_before += plain[i](v, 2) < o.floor.z_mm - o.floor.margin_mm;
    EXPECT_EQ(b.below_floor, below_before);
    EXPECT_GT(b.below_floor, 20) << "the test's floor must cut the body";
    EXPECT_GE(b.held_on_floor, b.below_floor);
    EXPECT_NEAR(b.floor_mm, o.floor.z_mm, 1e-9);
    const double lowest = b.vertices.col(2).minCoeff();
    std::printf("frame %d: %d vertices below a floor at %.1f mm, lowest after %.2f mm below it, %d held\n", fx.prepared[i].frame,
                b.below_floor, o.floor.z_mm, o.floor.z_mm - lowest, b.held_on_floor);
    EXPECT_GT(lowest, o.floor.z_mm - o.floor.margin_mm - 3.0) << "frame " << fx.prepared[i].frame;
    // The upper body stays where the points put it.
    const Eigen::Index top = [&] { Eigen::Index t; plain[i].col(2).maxCoeff(&t); return t; }();
    EXPECT_LT((b.vertices.row(top) - plain[i].row(top)).norm(), 5.0);
  }
}

TEST(ModelDenseSurface, the_lowest_paw_is_the_floor_when_asked) {
  const auto& fx = dense_fixture();
  model::DenseSurfaceOptions o;
  o.floor.source = model::FloorBound::Source::lowest_paw;
  const auto b = model::dense_surfaces(fx.cm, fx.prepared, fx.points, o);
  for (size_t i = 0; i < b.size(); ++i) {
    const Eigen::MatrixXd kp = fx.prepared[i].transform.to_world(fx.prepared[i].keypoints);
    double lowest_paw = 1e30;
    for (int k = 0; k < fx.cm.K(); ++k)
      if (fx.cm.keypoint_names[k].rfind("paw_", 0) == 0 && fx.prepared[i].observed[k]) lowest_paw = std::min(lowest_paw, kp(k, 2));
    EXPECT_NEAR(b[i].floor_mm, lowest_paw, 1e-9);
    EXPECT_GT(b[i].vertices.col(2).minCoeff(), lowest_paw - o.floor.margin_mm - 3.0);
  }
}

TEST(ModelDenseSurface, tail_landmarks_lie_on_the_tail_and_pull_it) {
  const auto& fx = dense_fixture();
  const auto places = model::surface_landmark_places(fx.cm, {"tail_middle", "tail_end"});
  ASSERT_EQ(places.size(), 2u);
  int base = -1, nose = -1;
  for (int k = 0; k < fx.cm.K(); ++k) {
    if (fx.cm.keypoint_names[k] == "tail_base") base = k;
    if (fx.cm.keypoint_names[k] == "nose") nose = k;
  }
  auto at = [&](const Eigen::MatrixXd& V, const geom::SurfacePoint& p) { return geom::surface_point_position(V, fx.cm.surface.F, p); };
  const Eigen::Vector3d b = at(fx.cm.surface.V, fx.cm.keypoint_places[base]), n = at(fx.cm.surface.V, fx.cm.keypoint_places[nose]);
  const Eigen::Vector3d mid = at(fx.cm.surface.V, places[0]), end = at(fx.cm.surface.V, places[1]);
  const double body = (n - b).norm(), unit = fx.cm.unit_mm;
  std::printf("canonical tail: middle %.1f mm, end %.1f mm from the tail base (nose %.1f mm)\n", (mid - b).norm() * unit,
              (end - b).norm() * unit, body * unit);
  EXPECT_GT((end - b).norm(), 0.6 * body) << "the tail's end is far behind the base";
  EXPECT_GT((end - n).norm(), (end - b).norm());
  EXPECT_GT((mid - b).norm(), 0.2 * (end - b).norm());
  EXPECT_LT((mid - b).norm(), 0.8 * (end - b).norm());
  EXPECT_THROW(model::surface_landmark_places(fx.cm, {"tail_tip"}), InputError);
  EXPECT_THROW(model::surface_landmark_places(fx.cm, {"tail:1.5"}), InputError);
  const auto quarter = model::surface_landmark_places(fx.cm, {"tail:0.25", "tail:1"});
  EXPECT_LT((at(fx.cm.surface.V, quarter[0]) - b).norm(), (mid - b).norm());
  EXPECT_EQ(quarter[1].face, places[1].face);

  // Targets 30 mm to the side of where the plain surface puts the two places: the bounded surface follows.
  const auto plain = model::dense_surfaces(fx.cm, fx.prepared, fx.points);
  model::SurfaceTargets t;
  t.names = {"tail_middle", "tail_end"};
  t.places = places;
  for (size_t i = 0; i < plain.size(); ++i) {
    Eigen::MatrixXd w(2, 3);
    for (int l = 0; l < 2; ++l) w.row(l) = at(plain[i], places[l]).transpose() + Eigen::RowVector3d(0, 30, 0);
    if (i == 1) w.row(1).setConstant(std::nan(""));  // not observed in this frame: pulls nothing
    t.world.push_back(w);
  }
  model::DenseSurfaceOptions o;
  o.targets = &t;
  const auto pulled = model::dense_surfaces(fx.cm, fx.prepared, fx.points, o);
  for (size_t i = 0; i < plain.size(); ++i) {
    const double mid_after = (at(pulled[i].vertices, places[0]).transpose() - t.world[i].row(0)).norm();
    EXPECT_LT(mid_after, 10.0) << "frame " << i;
    if (i == 1) continue;
    const double end_after = (at(pulled[i].vertices, places[1]).transpose() - t.world[i].row(1)).norm();
    std::printf("frame %zu: tail end %.1f mm from its target (30 before), middle %.1f\n", i, end_after, mid_after);
    EXPECT_LT(end_after, 10.0) << "frame " << i;
  }
}

}  // namespace
}  // namespace ratbody
