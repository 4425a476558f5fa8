// kernels_ref/polar3: the rotation factor of 3×3 matrices of every awkward kind, in double and float.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "kernels_ref/polar3.hpp"

using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

namespace {

Mat3 polar(const Mat3& A) {
  Mat3 R;
  ratbody::ref::polar3(A.data(), R.data());
  return R;
}

Eigen::Matrix<float, 3, 3, Eigen::RowMajor> polar_f(const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>& A) {
  Eigen::Matrix<float, 3, 3, Eigen::RowMajor> R;
  ratbody::ref::polar3(A.data(), R.data());
  return R;
}

// The reference answer: U diag(1, 1, det(U Vᵀ)) Vᵀ from Eigen's SVD (singular values descending).
Mat3 svd_rotation(const Mat3& A) {
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d(1, 1, (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1);
  return svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
}

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized().toRotationMatrix();
}

void expect_rotation(const Mat3& R, double tol, const std::string& what) {
  EXPECT_LT((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff(), tol) << what << "\n" << R;
  EXPECT_NEAR(R.determinant(), 1.0, tol) << what;
  EXPECT_TRUE(R.allFinite()) << what;
}

}  // namespace

TEST(Polar3, RandomMatricesMatchSvd) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  for (int t = 0; t < 2000; ++t) {
    Mat3 A;
    for (int k = 0; k < 9; ++k) A.data()[k] = g(rng);
    const Mat3 R = polar(A);
    expect_rotation(R, 1e-12, "random");
    // The polar factor's condition is 1/(σ2 + σ3) (σ3 signed): compare where that is moderate.
    Eigen::JacobiSVD<Mat3> svd(A);
    const auto s = svd.singularValues();
    const double gap = s(1) + (A.determinant() < 0 ? -s(2) : s(2));
    if (gap > 1e-3) EXPECT_LT((R - svd_rotation(A)).cwiseAbs().maxCoeff(), 1e-9 / gap) << A;
  }
}

TEST(Polar3, RotationTimesSymmetricPositiveDefiniteGivesTheRotation) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.1, 10);
  for (int t = 0; t < 500; ++t) {
    const Mat3 Q = random_rotation(rng), W = random_rotation(rng);
    const Mat3 P = W * Eigen::Vector3d(u(rng), u(rng), u(rng)).asDiagonal() * W.transpose();
    EXPECT_LT((polar(Q * P) - Q).cwiseAbs().maxCoeff(), 1e-11);
  }
  EXPECT_LT((polar(Mat3::Identity()) - Mat3::Identity()).norm(), 1e-15);
}

TEST(Polar3, ReflectionsGiveTheClosestProperRotation) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.5, 3);
  for (int t = 0; t < 500; ++t) {
    const Mat3 Q = random_rotation(rng), W = random_rotation(rng);
    // det < 0, a distinct smallest singular value: the answer flips that direction.
    const Mat3 A = Q * Eigen::Vector3d(3 + u(rng), 2 + u(rng) * 0.3, -u(rng) * 0.3).asDiagonal() * W.transpose();
    ASSERT_LT(A.determinant(), 0);
    const Mat3 R = polar(A);
    expect_rotation(R, 1e-12, "reflected");
    EXPECT_LT((R - svd_rotation(A)).cwiseAbs().maxCoeff(), 1e-10);
  }
  // A pure reflection: some rotation (the answer is not unique), but a rotation.
  expect_rotation(polar(Eigen::Vector3d(1, 1, -1).asDiagonal().toDenseMatrix()), 1e-14, "diag(1,1,-1)");
  expect_rotation(polar(-Mat3::Identity()), 1e-14, "-I");
}

TEST(Polar3, RankDeficientAndZero) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g;
  for (int t = 0; t < 500; ++t) {
    const Mat3 Q = random_rotation(rng), W = random_rotation(rng);
    const double s0 = 1 + std::abs(g(rng)), s1 = std::abs(g(rng));
    const Mat3 rank2 = Q * Eigen::Vector3d(s0 + s1, s1 + 0.5, 0).asDiagonal() * W.transpose();
    const Mat3 R2 = polar(rank2);
    expect_rotation(R2, 1e-12, "rank 2");
    EXPECT_LT((R2 - svd_rotation(rank2)).cwiseAbs().maxCoeff(), 1e-8);  // unique: σ2 + σ3 > 0
    const Mat3 rank1 = Q * Eigen::Vector3d(s0, 0, 0).asDiagonal() * W.transpose();
    const Mat3 R1 = polar(rank1);
    expect_rotation(R1, 1e-12, "rank 1");
    EXPECT_NEAR((R1 * W.col(0)).dot(Q.col(0)), 1.0, 1e-10);  // maps the one direction it can see
    Eigen::Vector3d a(g(rng), g(rng), g(rng)), b(g(rng), g(rng), g(rng));
    expect_rotation(polar(a * b.transpose()), 1e-12, "outer product");
  }
  const Mat3 R0 = polar(Mat3::Zero());
  EXPECT_EQ(R0, Mat3::Identity());
}

TEST(Polar3, BadlyScaled) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (double scale : {1e-150, 1e-30, 1e-8, 1e8, 1e30, 1e150}) {
    for (int t = 0; t < 100; ++t) {
      Mat3 A;
      for (int k = 0; k < 9; ++k) A.data()[k] = g(rng);
      const Mat3 R = polar(scale * A);
      expect_rotation(R, 1e-12, "scale " + std::to_string(scale));
      EXPECT_LT((R - polar(A)).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
  // Columns of wildly different magnitude (ill-conditioned but full rank).
  for (int t = 0; t < 200; ++t) {
    const Mat3 Q = random_rotation(rng), W = random_rotation(rng);
    const Mat3 A = Q * Eigen::Vector3d(1e6, 1, 1e-6).asDiagonal() * W.transpose();
    const Mat3 R = polar(A);
    expect_rotation(R, 1e-12, "ill-conditioned");
    EXPECT_LT((R - Q * W.transpose()).cwiseAbs().maxCoeff(), 1e-5);
  }
}

TEST(Polar3, FloatVersionIsARotationAndAgrees) {
  std::mt19937 rng(6);
  std::normal_distribution<float> g;
  for (int t = 0; t < 1000; ++t) {
    Eigen::Matrix<float, 3, 3, Eigen::RowMajor> A;
    for (int k = 0; k < 9; ++k) A.data()[k] = g(rng);
    if (t % 3 == 1) A.col(2) = A.col(0) * 0.5f + A.col(1);  // rank 2
    if (t % 3 == 2) A.row(0) *= -1;                          // reflected
    const auto R = polar_f(A);
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff(), 1e-5f);
    EXPECT_NEAR(R.determinant(), 1.0f, 1e-5f);
    const Mat3 Rd = polar(A.cast<double>());
    Eigen::JacobiSVD<Mat3> svd(A.cast<double>());
    const auto s = svd.singularValues();
    const double gap = s(1) + (A.cast<double>().determinant() < 0 ? -s(2) : s(2));
    if (gap > 1e-2) EXPECT_LT((R.cast<double>() - Rd).cwiseAbs().maxCoeff(), 1e-5 / gap);
  }
}

TEST(Polar3, FloatBadlyScaledAndDegenerate) {
  std::mt19937 rng(7);
  std::normal_distribution<float> g;
  for (float scale : {1e-30f, 1e-10f, 1e10f, 1e30f}) {
    for (int t = 0; t < 200; ++t) {
      Eigen::Matrix<float, 3, 3, Eigen::RowMajor> A;
      for (int k = 0; k < 9; ++k) A.data()[k] = g(rng);
      if (t % 4 == 1) A.row(2).setZero();                     // rank 2
      if (t % 4 == 2) A = A.col(0) * A.row(1).eval() * 0.3f;  // rank 1
      if (t % 4 == 3) A.col(1) *= -1;                         // reflected
      const auto R = polar_f((scale * A).eval());
      ASSERT_TRUE(R.allFinite()) << scale;
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff(), 1e-5f) << scale;
      EXPECT_NEAR(R.determinant(), 1.0f, 1e-5f) << scale;
      if (t % 4 == 2) {  // rank 1, A = a bᵀ: only R b̂ = â is determined
        const Eigen::Vector3f a = A.col(0).normalized(), b = A.row(0).transpose().normalized();
        const float sign = A(0, 0) * a(0) * b(0) >= 0 ? 1.0f : -1.0f;  // A = |A| (±a)(b)ᵀ
        EXPECT_NEAR((R * b).dot(sign * a), 1.0f, 1e-4f) << scale;
      } else {
        EXPECT_LT((R - polar_f(A)).cwiseAbs().maxCoeff(), 1e-4f) << scale << " kind " << t % 4;
      }
    }
  }
  EXPECT_EQ(polar_f(Eigen::Matrix<float, 3, 3, Eigen::RowMajor>::Zero()), (Eigen::Matrix<float, 3, 3, Eigen::RowMajor>::Identity()));
}
