// model::add_keypoint_noise (include/ratbody/model/keypoint_noise.hpp): observed keypoints move by the
// distribution's draws in keypoint order, missing ones stay; one distribution kept over frames is one stream.
#include <gtest/gtest.h>

#include <random>

#include "ratbody/model/keypoint_noise.hpp"

using namespace ratbody;

namespace {

model::Frame frame_with_missing() {
  model::Frame f;
  f.keypoints = Eigen::MatrixXd::Constant(4, 3, 10.0);
  f.observed = {true, false, true, true};
  f.keypoints.row(1).setZero();
  return f;
}

TEST(ModelKeypointNoise, observed_keypoints_get_the_draws_in_order_and_missing_ones_stay) {
  model::Frame f = frame_with_missing();
  std::mt19937_64 rng(5), same(5);
  std::normal_distribution<double> g(0, 3), h(0, 3);
  model::add_keypoint_noise(f, g, rng);
  EXPECT_EQ(f.keypoints.row(1), Eigen::RowVector3d::Zero()) << "a missing keypoint stays as the reader left it";
  for (int k : {0, 2, 3})
    for (int c = 0; c < 3; ++c) EXPECT_EQ(f.keypoints(k, c), 10.0 + h(same)) << k << "," << c;
}

// libstdc++'s normal_distribution draws in pairs and keeps the second: the helper takes it by reference, so that
// frames noised one after another read one stream, as the loops it replaced did in train and eval.
TEST(ModelKeypointNoise, one_distribution_over_frames_is_one_stream) {
  model::Frame a = frame_with_missing(), b = frame_with_missing();
  std::mt19937_64 rng(11), ref(11);
  std::normal_distribution<double> g(0, 1), h(0, 1);
  model::add_keypoint_noise(a, g, rng);
  model::add_keypoint_noise(b, g, rng);  // 9 draws each: the 10th of the stream is the pair's kept second
  std::vector<double> stream;
  for (int i = 0; i < 18; ++i) stream.push_back(h(ref));
  int i = 0;
  for (const model::Frame* f : {&a, &b})
    for (int k : {0, 2, 3})
      for (int c = 0; c < 3; ++c) EXPECT_EQ(f->keypoints(k, c), 10.0 + stream[i++]);
  // A distribution made afresh for the second frame drops the kept draw: other numbers.
  model::Frame fresh = frame_with_missing();
  std::mt19937_64 rng2(11);
  std::normal_distribution<double> g1(0, 1);
  model::add_keypoint_noise(a = frame_with_missing(), g1, rng2);
  std::normal_distribution<double> g2(0, 1);
  model::add_keypoint_noise(fresh, g2, rng2);
  EXPECT_NE(fresh.keypoints(0, 0), b.keypoints(0, 0));
}

}  // namespace
