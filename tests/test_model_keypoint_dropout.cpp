// Keypoint dropout (include/ratbody/model/keypoint_dropout.hpp): the share dropped follows p, a dropped keypoint
// is missing as a reader leaves it, at least `keep` stay, the draws are the seed's, and a bad p is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/model/keypoint_dropout.hpp"

using namespace ratbody;

namespace {
model::Frame frame_of(int K, std::mt19937_64& rng) {
  model::Frame f;
  f.keypoints = Eigen::MatrixXd::Zero(K, 3);
  f.observed.assign(K, true);
  std::normal_distribution<double> g(0, 30);
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < 3; ++c) f.keypoints(k, c) = 50 + g(rng);
  f.observed[3] = false;  // one already missing
  f.keypoints.row(3).setZero();
  return f;
}
}  // namespace

TEST(ModelKeypointDropout, DropsAboutPAndLeavesMissingKeypointsAsAReaderDoes) {
  std::mt19937_64 data(7), rng(11);
  const int K = 10, frames = 4000;
  long dropped = 0, observed_before = 0;
  for (int i = 0; i < frames; ++i) {
    model::Frame f = frame_of(K, data);
    const model::Frame before = f;
    observed_before += before.observed_count();
    const int n = model::drop_keypoints(f, 0.2, 3, rng);
    dropped += n;
    EXPECT_EQ(f.observed_count(), before.observed_count() - n);
    EXPECT_FALSE(f.observed[3]) << "a missing keypoint stays missing";
    for (int k = 0; k < K; ++k) {
      if (f.observed[k]) EXPECT_EQ(f.keypoints.row(k), before.keypoints.row(k)) << "kept keypoints are untouched";
      else EXPECT_TRUE(f.keypoints.row(k).isZero());
    }
  }
  const double share = double(dropped) / double(observed_before);
  EXPECT_NEAR(share, 0.2, 0.01) << dropped << " of " << observed_before;
}

TEST(ModelKeypointDropout, KeepsAtLeastKeepAndFollowsTheSeed) {
  std::mt19937_64 data(3);
  const model::Frame f0 = frame_of(10, data);
  for (int s = 0; s < 50; ++s) {
    model::Frame f = f0;
    std::mt19937_64 rng(s);
    model::drop_keypoints(f, 0.9, 4, rng);
    EXPECT_GE(f.observed_count(), 4);
    model::Frame g = f0;
    std::mt19937_64 same(s);
    model::drop_keypoints(g, 0.9, 4, same);
    EXPECT_EQ(f.observed, g.observed) << "seed " << s;
  }
  model::Frame f = f0;
  std::mt19937_64 rng(1);
  EXPECT_EQ(model::drop_keypoints(f, 0, 3, rng), 0);
  EXPECT_EQ(f.observed, f0.observed);
  EXPECT_THROW(model::drop_keypoints(f, 1.5, 3, rng), InputError);
  EXPECT_THROW(model::drop_keypoints(f, std::nan(""), 3, rng), InputError);
}
