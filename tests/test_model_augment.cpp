// Left-right mirroring (include/ratbody/model/augment.hpp): twin names, the reflection through the body's sagittal
// plane, and mirroring twice giving the frame back.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "ratbody/model/augment.hpp"

using namespace ratbody;

TEST(ModelAugment, TwinNames) {
  EXPECT_EQ(model::mirror_name("ear_left"), "ear_right");
  EXPECT_EQ(model::mirror_name("paw_back_right"), "paw_back_left");
  EXPECT_EQ(model::mirror_name("ShoulderL"), "ShoulderR");
  EXPECT_EQ(model::mirror_name("KneeR"), "KneeL");
  EXPECT_EQ(model::mirror_name("HandLeft"), "HandRight");
  EXPECT_FALSE(model::mirror_name("SpineM").has_value());
  EXPECT_FALSE(model::mirror_name("nose").has_value());
  EXPECT_FALSE(model::mirror_name("d00").has_value());
  EXPECT_FALSE(model::mirror_name("TAIL").has_value());  // no lower-case letter before the L
}

TEST(ModelAugment, MirrorReflectsThroughTheSagittalPlaneAndSwapsTwins) {
  const std::vector<std::string> names = {"nose", "ear_left", "ear_right", "tail_base"};
  model::Frame f;
  f.session = "s", f.individual = "r", f.frame = 3;
  // Tail base at (10, 20, 5), nose along the world's +y: the body frame's x is world +y, its y world −x.
  f.keypoints = Eigen::MatrixXd(4, 3);
  f.keypoints << 10, 120, 40, 4, 100, 45, 17, 101, 44, 10, 20, 5;
  f.observed = {true, true, true, true};
  f.markers["ShoulderL"] = Eigen::Vector3d(3, 80, 30);   // the rat's left is world −x
  f.markers["SpineM"] = Eigen::Vector3d(11, 60, 40);
  f.markers["SpineL"] = Eigen::Vector3d(12, 40, 35);     // lower spine: no SpineR, so a midline point
  const std::set<std::string> ids = {"ShoulderL", "ShoulderR", "SpineM", "SpineL"};
  const auto g = model::mirror_frame(f, names, ids);
  ASSERT_TRUE(g.has_value());
  // Reflection x ↦ 20 − x (the plane x = 10), y and z kept.
  EXPECT_TRUE(g->keypoints.row(0).isApprox(Eigen::RowVector3d(10, 120, 40)));
  EXPECT_TRUE(g->keypoints.row(1).isApprox(Eigen::RowVector3d(3, 101, 44))) << g->keypoints;  // ear_left ← mirrored ear_right
  EXPECT_TRUE(g->keypoints.row(2).isApprox(Eigen::RowVector3d(16, 100, 45)));
  ASSERT_EQ(g->markers.count("ShoulderR"), 1u);
  EXPECT_EQ(g->markers.count("ShoulderL"), 0u);
  EXPECT_TRUE(g->markers.at("ShoulderR").isApprox(Eigen::Vector3d(17, 80, 30)));
  EXPECT_TRUE(g->markers.at("SpineL").isApprox(Eigen::Vector3d(8, 40, 35)));
  // Twice is the frame itself.
  const auto h = model::mirror_frame(*g, names, ids);
  ASSERT_TRUE(h.has_value());
  EXPECT_LT((h->keypoints - f.keypoints).cwiseAbs().maxCoeff(), 1e-12);
  for (const auto& [id, x] : f.markers) EXPECT_LT((h->markers.at(id) - x).norm(), 1e-12) << id;
  // No tail base: no body frame, no mirror.
  f.observed[3] = false;
  EXPECT_FALSE(model::mirror_frame(f, names, ids).has_value());
}
