// The ridge baseline in the body frame (include/ratbody/model/ridge_baseline.hpp): it recovers a known linear map,
// chooses a small λ for clean data and the largest for pure noise, ignores masked points, and is equivariant under
// rotations and moves about +z.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/model/ridge_baseline.hpp"

using namespace ratbody;
using model::RidgeBaseline;
using model::RidgeFrame;

namespace {

const std::vector<std::string> kNames = {"nose", "eye_left", "eye_right", "ear_left", "ear_right",
                                         "paw_front_left", "paw_front_right", "paw_back_left", "paw_back_right", "tail_base"};

// A synthetic world: body-frame keypoints from 4 latent pose variables (tail base at 0, nose on +x), points a known
// linear map of them plus noise, each frame turned by a random yaw and moved.
struct Synthetic {
  Eigen::MatrixXd base, basis[4];  // K×3 each
  Eigen::MatrixXd M;               // (N·3) × (3K)
  Eigen::VectorXd c;               // N·3
  int N = 6;
  explicit Synthetic(uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0, 1);
    base = Eigen::MatrixXd::Zero(10, 3);
    base << 100, 0, 30, 90, 8, 38, 90, -8, 38, 80, 12, 40, 80, -12, 40, 70, 20, 0, 70, -20, 0, 20, 25, 0, 20, -25, 0, 0, 0, 0;  // tail base at the body frame's origin
    for (auto& b : basis) {
      b = Eigen::MatrixXd::Zero(10, 3);
      for (int k = 0; k < 9; ++k)
        for (int a = 0; a < 3; ++a) b(k, a) = 5 * g(rng);
      b(0, 1) = 0;  // the nose stays on the body frame's x axis
    }
    M = Eigen::MatrixXd::Zero(3 * N, 30);
    for (int r = 0; r < 3 * N; ++r)
      for (int q = 0; q < 30; ++q) M(r, q) = 0.2 * g(rng);
    c = Eigen::VectorXd::Zero(3 * N);
    for (int r = 0; r < 3 * N; ++r) c(r) = 30 * g(rng);
  }
  // One frame: keypoints and points in world mm, noise σ on the points.
  RidgeFrame frame(std::mt19937_64& rng, double sigma) const {
    std::normal_distribution<double> g(0, 1);
    std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
    Eigen::MatrixXd kb = base;
    for (const auto& b : basis) kb += g(rng) * b;
    const Eigen::VectorXd raw = kb.reshaped<Eigen::RowMajor>();
    Eigen::VectorXd y = M * raw + c;
    for (Eigen::Index r = 0; r < y.size(); ++r) y(r) += sigma * g(rng);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::RowVector3d t(200 * g(rng), 200 * g(rng), 0);
    RidgeFrame f;
    f.keypoints = (kb * R.transpose()).rowwise() + t;
    f.observed.assign(10, true);
    const Eigen::MatrixXd yb = y.reshaped<Eigen::RowMajor>(N, 3);
    f.points = (yb * R.transpose()).rowwise() + t;
    f.mask.assign(static_cast<size_t>(N), true);
    return f;
  }
  // The noiseless truth of a frame's points.
  Eigen::MatrixXd truth(const RidgeFrame& f) const {
    const auto b = model::body_frame(f.keypoints, f.observed, model::BodyFrameRoles::from_names(kNames));
    const Eigen::MatrixXd kb = b->to_body(f.keypoints);
    const Eigen::VectorXd y = M * Eigen::VectorXd(kb.reshaped<Eigen::RowMajor>()) + c;
    return b->to_world(y.reshaped<Eigen::RowMajor>(N, 3));
  }
};

std::vector<RidgeFrame> frames(const Synthetic& s, int n, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<RidgeFrame> out;
  for (int i = 0; i < n; ++i) out.push_back(s.frame(rng, sigma));
  return out;
}

double mean_error(const RidgeBaseline& r, const Synthetic& s, const std::vector<RidgeFrame>& test) {
  double sum = 0;
  int n = 0;
  for (const auto& f : test) {
    const auto p = r.predict(f.keypoints, f.observed);
    EXPECT_TRUE(p.has_value());
    const Eigen::MatrixXd t = s.truth(f);
    for (int j = 0; j < s.N; ++j) sum += (p->row(j) - t.row(j)).norm(), ++n;
  }
  return sum / n;
}

}  // namespace

TEST(ModelRidge, RecoversAKnownLinearMapInTheBodyFrame) {
  const Synthetic s(3);
  const auto train = frames(s, 400, 0.5, 1), val = frames(s, 100, 0.5, 2), test = frames(s, 100, 0, 3);
  const RidgeBaseline r = RidgeBaseline::fit(kNames, train, val);
  EXPECT_TRUE(r.chosen_on_validation());
  EXPECT_LE(r.lambda(), 1e-2) << "clean data wants little shrinkage";
  // The noise is 0.5 mm per axis on 400 frames: the fitted map is within a fraction of a millimetre of the truth.
  EXPECT_LT(mean_error(r, s, test), 0.25);
  // The points range over tens of mm: a constant (the mean) would be far off.
  double spread = 0;
  for (const auto& f : test) spread += (s.truth(f).row(0) - s.truth(test[0]).row(0)).norm() / test.size();
  EXPECT_GT(spread, 10);
}

TEST(ModelRidge, ChoosesTheLargestLambdaForPureNoiseAndASmallOneForSignal) {
  const Synthetic s(4);
  auto train = frames(s, 60, 0, 5), val = frames(s, 60, 0, 6);
  // Targets independent of the keypoints: only the mean can be learnt, so the most shrinkage wins.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0, 20);
  auto noisy = [&](std::vector<RidgeFrame> fs) {
    for (auto& f : fs)
      for (Eigen::Index j = 0; j < f.points.rows(); ++j) f.points.row(j) = f.keypoints.row(9) + Eigen::RowVector3d(g(rng), g(rng), g(rng));
    return fs;
  };
  // Isotropic offsets from the tail base drawn per frame are pure noise in the body frame too.
  const RidgeBaseline pure = RidgeBaseline::fit(kNames, noisy(train), noisy(val));
  EXPECT_GE(pure.lambda(), 1.0) << "pure noise wants (nearly) all shrinkage";
  EXPECT_LT(pure.lambda_curve().back().second, 1.02 * [&] {
    double m = 1e300;
    for (const auto& [l, e] : pure.lambda_curve()) m = std::min(m, e);
    return m;
  }());
  EXPECT_GT(pure.lambda_curve().front().second, pure.lambda_curve().back().second) << "no shrinkage overfits the noise";
  const RidgeBaseline signal = RidgeBaseline::fit(kNames, train, val);
  EXPECT_LT(signal.lambda(), 1e-3);
  // The curve is the validation error of every λ, in grid order, and the chosen λ is its minimum.
  ASSERT_EQ(signal.lambda_curve().size(), 17u);
  for (const auto& [l, e] : signal.lambda_curve()) EXPECT_LE(signal.selection_error_mm(), e);
  EXPECT_NEAR(signal.lambda(), [&] {
    for (const auto& [l, e] : signal.lambda_curve())
      if (e == signal.selection_error_mm()) return l;
    return -1.0;
  }(), 1e-6 * signal.lambda());
  EXPECT_GT(signal.lambda_curve().back().second, 5 * signal.lambda_curve().front().second) << "too much shrinkage loses the signal";
}

TEST(ModelRidge, WithoutValidationFramesChoosesByFoldsOfTheTrainingFrames) {
  const Synthetic s(5);
  const auto train = frames(s, 300, 0.5, 8), test = frames(s, 50, 0, 9);
  const RidgeBaseline r = RidgeBaseline::fit(kNames, train, {});
  EXPECT_FALSE(r.chosen_on_validation());
  EXPECT_LE(r.lambda(), 1e-2);
  EXPECT_LT(mean_error(r, s, test), 0.3);
}

TEST(ModelRidge, MaskedPointsAndMissingKeypointsAreIgnored) {
  const Synthetic s(6);
  auto train = frames(s, 400, 0.5, 10);
  const auto val = frames(s, 100, 0.5, 11), test = frames(s, 100, 0, 12);
  // Half the frames have point 0 unlabelled with a wild value there: it must not reach the fit.
  for (size_t i = 0; i < train.size(); i += 2) train[i].mask[0] = false, train[i].points.row(0).setConstant(1e6);
  // Point 5 is never labelled: not fitted, predicted as NaN.
  for (auto& f : train) f.mask[5] = false;
  const RidgeBaseline r = RidgeBaseline::fit(kNames, train, val);
  EXPECT_FALSE(r.has_point(5));
  EXPECT_TRUE(r.has_point(0));
  double err0 = 0;
  for (const auto& f : test) err0 += (r.predict(f.keypoints, f.observed)->row(0) - s.truth(f).row(0)).norm() / test.size();
  EXPECT_LT(err0, 0.3);
  EXPECT_TRUE(std::isnan((*r.predict(test[0].keypoints, test[0].observed))(5, 0)));
  // A frame with an eye missing is still predicted (the eye's features at their mean); without a tail base it is not.
  RidgeFrame f = test[0];
  f.observed[1] = false;
  f.keypoints.row(1).setConstant(std::nan(""));
  const auto p = r.predict(f.keypoints, f.observed);
  ASSERT_TRUE(p.has_value());
  EXPECT_TRUE(p->topRows(5).allFinite());
  f.observed[9] = false;
  EXPECT_FALSE(r.predict(f.keypoints, f.observed).has_value());
  // Without the nose the eyes and ears point the body frame.
  RidgeFrame g = test[1];
  g.observed[0] = false;
  EXPECT_TRUE(r.predict(g.keypoints, g.observed).has_value());
}

TEST(ModelRidge, RotatingAFrameAboutUpRotatesItsPrediction) {
  const Synthetic s(7);
  const RidgeBaseline r = RidgeBaseline::fit(kNames, frames(s, 200, 1.0, 13), frames(s, 50, 1.0, 14));
  for (const auto& f : frames(s, 10, 0, 15)) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(1.234, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::RowVector3d t(13, -40, 7);
    const Eigen::MatrixXd moved = (f.keypoints * R.transpose()).rowwise() + t;
    const Eigen::MatrixXd a = (*r.predict(f.keypoints, f.observed) * R.transpose()).rowwise() + t;
    const Eigen::MatrixXd b = *r.predict(moved, f.observed);
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(ModelRidge, StoredPartsPredictTheSame) {
  const Synthetic s(8);
  const RidgeBaseline r = RidgeBaseline::fit(kNames, frames(s, 100, 1.0, 16), frames(s, 30, 1.0, 17));
  const RidgeBaseline q = RidgeBaseline::from_parts(r.keypoint_names(), r.feature_mean(), r.feature_std(), r.weights(), r.bias(),
                                                    r.fitted(), r.lambda());
  const auto f = frames(s, 1, 0, 18)[0];
  EXPECT_EQ(*r.predict(f.keypoints, f.observed), *q.predict(f.keypoints, f.observed));
}

TEST(ModelRidge, BadInputNamesWhatIsWrong) {
  const Synthetic s(9);
  auto train = frames(s, 20, 1.0, 19);
  EXPECT_THROW(RidgeBaseline::fit({"nose", "ear_left"}, train, {}), InputError);  // no tail_base
  try {
    RidgeBaseline::fit({"nose", "eye_left", "eye_right", "ear_left", "ear_right", "a", "b", "c", "d", "e"}, train, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tail_base"), std::string::npos);
  }
  train[3].keypoints(2, 1) = std::nan("");
  try {
    RidgeBaseline::fit(kNames, train, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("training frame 3"), std::string::npos);
  }
}
