// Pose novelty (include/ratbody/model/pose_novelty.hpp): zero on a reference pose wherever and however the rat is
// turned, the RMS body-frame distance to the nearest reference pose otherwise, missing keypoints left out, the stored
// form round-trips, and frames it cannot judge or bad lists get nullopt or a clear error.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/model/pose_novelty.hpp"

using namespace ratbody;
using model::Frame;
using model::PoseNovelty;

namespace {

const std::vector<std::string> kNames = {"nose", "eye_left", "eye_right", "ear_left", "ear_right",
                                         "paw_front_left", "paw_front_right", "paw_back_left", "paw_back_right", "tail_base"};

// A body-frame pose (tail base at 0, nose on +x) from a seed, as a frame turned by `yaw` and moved by `t`.
Eigen::MatrixXd random_pose(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0, 4);
  Eigen::MatrixXd kb(10, 3);
  kb << 100, 0, 30, 90, 8, 38, 90, -8, 38, 80, 12, 40, 80, -12, 40, 70, 20, 0, 70, -20, 0, 20, 25, 0, 20, -25, 0, 0, 0, 0;
  for (int k = 1; k < 9; ++k)
    for (int a = 0; a < 3; ++a) kb(k, a) += g(rng);
  kb(0, 2) += g(rng);  // the nose stays on the body frame's x axis
  return kb;
}

Frame placed(const Eigen::MatrixXd& body, double yaw, const Eigen::RowVector3d& t) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Frame f;
  f.session = "s", f.individual = "r";
  f.keypoints = (body * R.transpose()).rowwise() + t;
  f.observed.assign(10, true);
  return f;
}

}  // namespace

TEST(PoseNovelty, IsZeroOnAReferencePoseTurnedAndMovedAndTheRmsDistanceToTheNearestOtherwise) {
  std::mt19937_64 rng(7);
  std::vector<Eigen::MatrixXd> poses;
  std::vector<Frame> reference;
  for (int i = 0; i < 50; ++i) {
    poses.push_back(random_pose(rng));
    reference.push_back(placed(poses.back(), 0.1 * i, Eigen::RowVector3d(10.0 * i, -3.0 * i, 0)));
  }
  const PoseNovelty n = PoseNovelty::fit(kNames, reference);
  EXPECT_EQ(n.reference_frames(), 50);
  for (int i = 0; i < 50; i += 7) {
    const Frame f = placed(poses[i], -2.0 + 0.3 * i, Eigen::RowVector3d(-400, 250, 0));
    EXPECT_NEAR(*n.novelty_mm(f.keypoints, f.observed), 0.0, 1e-3) << "reference pose " << i;
  }
  // A new pose: its novelty is the RMS over the 9 keypoints other than the tail base of the distance to the nearest
  // reference pose, computed here by brute force in double.
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::MatrixXd q = random_pose(rng);
    double best = 1e300;
    for (const auto& p : poses) best = std::min(best, std::sqrt((p - q).topRows(9).rowwise().squaredNorm().sum() / 9));
    const Frame f = placed(q, 1.0 + trial, Eigen::RowVector3d(5, 5, 0));
    EXPECT_GT(best, 1.0);
    EXPECT_NEAR(*n.novelty_mm(f.keypoints, f.observed), best, 1e-3 * best);
  }
}

TEST(PoseNovelty, LeavesOutMissingKeypointsAndCannotJudgeAFrameWithoutABodyFrame) {
  std::mt19937_64 rng(3);
  const Eigen::MatrixXd p = random_pose(rng);
  const PoseNovelty n = PoseNovelty::fit(kNames, {placed(p, 0, Eigen::RowVector3d::Zero())});
  Frame f = placed(p, 0.5, Eigen::RowVector3d(1, 2, 0));
  f.keypoints.row(6) += Eigen::RowVector3d(0, 0, 30);  // one paw moved by 30 mm: RMS over 9 keypoints
  EXPECT_NEAR(*n.novelty_mm(f.keypoints, f.observed), 30.0 / 3.0, 1e-3);
  f.observed[6] = false;  // missing: not compared
  EXPECT_NEAR(*n.novelty_mm(f.keypoints, f.observed), 0.0, 1e-3);
  f.observed[9] = false;  // no tail base: no body frame
  EXPECT_FALSE(n.novelty_mm(f.keypoints, f.observed).has_value());
  Frame few = placed(p, 0, Eigen::RowVector3d::Zero());
  few.observed.assign(10, false);
  few.observed[0] = few.observed[9] = few.observed[5] = true;  // two comparable keypoints besides the tail base
  EXPECT_FALSE(n.novelty_mm(few.keypoints, few.observed).has_value());
}

TEST(PoseNovelty, StoredFormRoundTripsAndKeepsAtMostMaxReferenceFramesEvenlySpaced) {
  std::mt19937_64 rng(11);
  std::vector<Frame> reference;
  for (int i = 0; i < 40; ++i) reference.push_back(placed(random_pose(rng), 0.2 * i, Eigen::RowVector3d::Zero()));
  reference[4].observed[2] = false;
  const PoseNovelty n = PoseNovelty::fit(kNames, reference, 10);
  EXPECT_EQ(n.reference_frames(), 10);
  const PoseNovelty::Stored stored = n.stored();
  for (float v : stored.poses) EXPECT_TRUE(std::isfinite(v)) << "a checkpoint's tensors stay finite";
  EXPECT_EQ(std::count(stored.observed.begin(), stored.observed.end(), 0.0f), 1 + 10) << "frame 4's eye_right and every tail base";
  const PoseNovelty back = PoseNovelty::from_stored(kNames, stored);
  EXPECT_EQ(back.reference_frames(), 10);
  for (int i = 0; i < 40; ++i) {
    const auto a = n.novelty_mm(reference[i].keypoints, reference[i].observed);
    EXPECT_EQ(*a, *back.novelty_mm(reference[i].keypoints, reference[i].observed));
    if (i % 4 == 0) EXPECT_NEAR(*a, 0.0, 1e-3) << "frame " << i << " is one of the kept (every 4th)";
  }
}

TEST(PoseNovelty, BadInputGetsAClearError) {
  std::mt19937_64 rng(5);
  Frame f = placed(random_pose(rng), 0, Eigen::RowVector3d::Zero());
  EXPECT_THROW(PoseNovelty::fit({"nose", "paw"}, {}), InputError);  // no tail base
  Frame headless = f;
  headless.observed.assign(10, false);
  try {
    PoseNovelty::fit(kNames, {headless});
    FAIL() << "no body frame in any reference frame";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no reference frame has a body frame"), std::string::npos) << e.what();
  }
  const PoseNovelty n = PoseNovelty::fit(kNames, {f});
  EXPECT_THROW(n.novelty_mm(Eigen::MatrixXd::Zero(9, 3), std::vector<bool>(9, true)), InputError);
  EXPECT_THROW(PoseNovelty::from_stored(kNames, {std::vector<float>(29), std::vector<float>(10, 1.0f)}), InputError);
  EXPECT_THROW(PoseNovelty::from_stored(kNames, {std::vector<float>(30), std::vector<float>(10, 0.5f)}), InputError);
}

TEST(PoseNovelty, QuantileInterpolatesOverThePresentValues) {
  const std::vector<std::optional<double>> v = {4.0, std::nullopt, 1.0, 3.0, 2.0};
  EXPECT_DOUBLE_EQ(*model::quantile_of(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(*model::quantile_of(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(*model::quantile_of(v, 0.9), 3.7);
  EXPECT_DOUBLE_EQ(*model::quantile_of(v, 1.0), 4.0);
  EXPECT_FALSE(model::quantile_of({std::nullopt}, 0.5).has_value());
}
