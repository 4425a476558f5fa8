// The keypoint smoother (model/keypoint_smoothing): polynomials it must keep exactly, the jitter it must remove,
// missing points it must not invent, tracks it must not mix, and bad arguments.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "ratbody/model/keypoint_smoothing.hpp"

namespace ratbody {
namespace {

constexpr int K = 4;

// A keypoint's true position at time t (frames): a smooth path, different per keypoint and rat.
Eigen::RowVector3d path(int k, double t, double offset) {
  return Eigen::RowVector3d(offset + 40 * std::sin(0.02 * t + k), 30 * std::cos(0.015 * t - k), 50 + 5 * k + 3 * std::sin(0.03 * t));
}

model::KeypointSmoothing uniform(double sigma, int degree) { return {std::vector<double>(K, sigma), degree}; }

// A track of `frames` frames (numbers first, first+1, ...), keypoints at `f(k, t)`.
template <class F>
std::vector<model::Frame> track(const std::string& rat, int first, int frames, F f) {
  std::vector<model::Frame> out;
  for (int i = 0; i < frames; ++i) {
    model::Frame fr;
    fr.session = "s", fr.individual = rat, fr.frame = first + i;
    fr.keypoints.resize(K, 3);
    fr.observed.assign(K, true);
    for (int k = 0; k < K; ++k) fr.keypoints.row(k) = f(k, double(first + i));
    out.push_back(fr);
  }
  return out;
}

TEST(KeypointSmoothing, keeps_polynomials_of_its_degree_exactly_through_gaps_and_missing_points) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> c(-2, 2);
  for (int degree = 0; degree <= 2; ++degree) {
    Eigen::Matrix<double, 3, 3> coef[K];
    for (auto& m : coef)
      for (int i = 0; i < 9; ++i) m(i) = c(rng);
    auto poly = [&](int k, double t) {
      Eigen::RowVector3d p = Eigen::RowVector3d::Zero();
      for (int q = 0; q <= degree; ++q) p += coef[k].row(q) * std::pow(t / 10, q) * 10;
      return p;
    };
    auto frames = track("r", 100, 60, poly);
    frames.erase(frames.begin() + 20, frames.begin() + 26);  // a gap of six frames
    for (size_t i = 0; i < frames.size(); i += 3) frames[i].observed[1] = false, frames[i].keypoints.row(1).setZero();
    std::shuffle(frames.begin(), frames.end(), rng);  // order must not matter
    model::smooth_keypoints(frames, uniform(2.5, degree));
    for (const auto& f : frames)
      for (int k = 0; k < K; ++k) {
        if (!f.observed[k]) continue;
        EXPECT_LT((f.keypoints.row(k) - poly(k, f.frame)).norm(), 1e-8) << "degree " << degree << " frame " << f.frame << " keypoint " << k;
      }
  }
}

TEST(KeypointSmoothing, removes_most_of_a_detectors_jitter_on_a_moving_rat) {
  auto clean = track("r", 0, 600, [](int k, double t) { return path(k, t, 0); });
  auto noisy = clean;
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 8);
  for (auto& f : noisy)
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) f.keypoints(k, c) += g(rng);
  auto rms = [&](const std::vector<model::Frame>& a) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) s += (a[i].keypoints - clean[i].keypoints).squaredNorm();
    return std::sqrt(s / (a.size() * K));
  };
  const double before = rms(noisy);
  auto smoothed = noisy;
  model::smooth_keypoints(smoothed, uniform(4, 2));
  // A local parabola with Gaussian weights of σ = 4 frames keeps 0.123 of the noise's variance in the middle
  // of a track (its equivalent kernel's Σ c²; the noise's σ × 0.351); the ends keep more. The path's own
  // curvature costs well under 0.1 mm here.
  EXPECT_NEAR(before, 8 * std::sqrt(3.0), 0.5);
  const double ratio = rms(smoothed) / before;
  EXPECT_GT(ratio, 0.33);  // it is a smoother, not an oracle
  EXPECT_LT(ratio, 0.39);
  auto clean_smoothed = clean;
  model::smooth_keypoints(clean_smoothed, uniform(4, 2));
  double bias = 0;
  for (size_t i = 0; i < clean.size(); ++i) bias = std::max(bias, (clean_smoothed[i].keypoints - clean[i].keypoints).cwiseAbs().maxCoeff());
  EXPECT_LT(bias, 0.1);
  EXPECT_GT(bias, 0.0);
}

TEST(KeypointSmoothing, cross_validation_picks_a_sigma_near_the_best_from_the_noisy_track_alone) {
  // A rat that moves briskly (periods of 1-2 s at 60 fps), so that smoothing too much costs.
  auto clean = track("r", 0, 900, [](int k, double t) {
    return Eigen::RowVector3d(40 * std::sin(0.1 * t + k), 30 * std::cos(0.06 * t - k), 50 + 20 * std::sin(0.2 * t));
  });
  // Keypoint k jitters with σ = 0, 1, 4 and 10 mm: the quieter a keypoint, the less it should be smoothed.
  const double jitter[K] = {0, 1, 4, 10};
  auto noisy = clean;
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (auto& f : noisy)
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) f.keypoints(k, c) += jitter[k] * g(rng);
  const std::vector<double> grid = {0.5, 1, 1.5, 2, 3, 4, 6, 8, 12};
  const auto choice = model::choose_keypoint_smoothing(noisy, 2, grid);
  ASSERT_EQ(choice.smoothing.sigma_frames.size(), size_t(K));
  // The true error of keypoint k smoothed with σ, against the clean path.
  auto true_rms = [&](int k, double sigma) {
    auto s = noisy;
    model::KeypointSmoothing one{std::vector<double>(K, 0), 2};
    one.sigma_frames[k] = sigma;
    model::smooth_keypoints(s, one);
    double e = 0;
    for (size_t i = 0; i < s.size(); ++i) e += (s[i].keypoints.row(k) - clean[i].keypoints.row(k)).squaredNorm();
    return std::sqrt(e / s.size());
  };
  for (int k = 1; k < K; ++k) {
    double best = INFINITY;
    for (double sg : grid) best = std::min(best, true_rms(k, sg));
    EXPECT_LT(true_rms(k, choice.smoothing.sigma_frames[k]), 1.15 * best) << "keypoint " << k << " sigma " << choice.smoothing.sigma_frames[k];
    // Leave-one-out predicts a point without its own jitter, so its error includes all of it.
    EXPECT_GT(choice.cv_rms_mm[k], jitter[k] * std::sqrt(3.0)) << k;
    EXPECT_LT(choice.cv_rms_mm[k], 1.3 * jitter[k] * std::sqrt(3.0)) << k;
  }
  // A clean track is barely smoothed: σ = 1, the smallest of the grid whose parabola has more than its 3 points.
  EXPECT_EQ(choice.smoothing.sigma_frames[0], 1);
  EXPECT_LT(choice.smoothing.sigma_frames[1], choice.smoothing.sigma_frames[2]);
  EXPECT_LT(choice.smoothing.sigma_frames[2], choice.smoothing.sigma_frames[3]);
  // The same track numbered 0, 10, 20, ... (a file holding every 10th frame): σ ten times larger, same errors.
  auto sparse = noisy;
  for (auto& f : sparse) f.frame *= 10;
  const auto sparse_choice = model::choose_keypoint_smoothing(sparse, 2, grid);
  for (int k = 0; k < K; ++k) {
    EXPECT_EQ(sparse_choice.smoothing.sigma_frames[k], 10 * choice.smoothing.sigma_frames[k]) << k;
    EXPECT_NEAR(sparse_choice.cv_rms_mm[k], choice.cv_rms_mm[k], 1e-9 * (1 + choice.cv_rms_mm[k])) << k;
  }
}

TEST(KeypointSmoothing, leaves_missing_points_missing_and_keeps_rats_and_sessions_apart) {
  auto a = track("a", 0, 40, [](int k, double t) { return path(k, t, 0); });
  auto b = track("b", 0, 40, [](int k, double t) { return path(k, t, 1000); });  // same frames, 1 m away
  auto c = track("a", 0, 40, [](int k, double t) { return path(k, t, -1000); });
  for (auto& f : c) f.session = "other";
  for (auto& f : a) f.observed[2] = false, f.keypoints.row(2).setConstant(7);
  std::vector<model::Frame> all = a;
  all.insert(all.end(), b.begin(), b.end());
  all.insert(all.end(), c.begin(), c.end());
  model::smooth_keypoints(all, uniform(3, 1));
  for (size_t i = 0; i < all.size(); ++i) {
    const auto& truth = i < 40 ? a[i] : i < 80 ? b[i - 40] : c[i - 80];
    for (int k = 0; k < K; ++k) {
      EXPECT_EQ(all[i].observed[k], truth.observed[k]);
      EXPECT_LT((all[i].keypoints.row(k) - truth.keypoints.row(k)).norm(), 1.0) << i << " " << k;  // nothing from a track 1 m away
    }
    if (i < 40) EXPECT_EQ(all[i].keypoints.row(2), Eigen::RowVector3d::Constant(7)) << "a missing point is not filled in";
  }
  auto lone = track("r", 5, 1, [](int k, double t) { return path(k, t, 0); });
  const auto before = lone;
  model::smooth_keypoints(lone, uniform(3, 2));  // one frame: nothing to fit but itself
  EXPECT_LT((lone[0].keypoints - before[0].keypoints).norm(), 1e-12);
  auto same = a;
  model::smooth_keypoints(same, uniform(0, 2));
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(same[i].keypoints, a[i].keypoints) << "sigma 0 is no smoothing";
}

TEST(KeypointSmoothing, rejects_bad_arguments_with_a_clear_error) {
  auto f = track("r", 0, 5, [](int k, double t) { return path(k, t, 0); });
  auto expect_error = [&](model::KeypointSmoothing s, std::vector<model::Frame> frames, const char* what) {
    try {
      model::smooth_keypoints(frames, s);
      ADD_FAILURE() << "no error for " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error(uniform(-1, 2), f, "sigma");
  expect_error(uniform(std::nan(""), 2), f, "sigma");
  expect_error(uniform(INFINITY, 2), f, "sigma");
  expect_error(uniform(2, 3), f, "degree");
  expect_error(uniform(2, -1), f, "degree");
  expect_error({{1, 2, 3}, 2}, f, "3 sigmas for 4 keypoints");
  auto dup = f;
  dup.push_back(f[2]);
  expect_error(uniform(2, 2), dup, "frame 2 of s/r appears twice");
  EXPECT_THROW(model::choose_keypoint_smoothing(f, 2, {1, 0}), std::invalid_argument);
  EXPECT_THROW(model::choose_keypoint_smoothing(dup, 2), std::invalid_argument);
}

}  // namespace
}  // namespace ratbody
