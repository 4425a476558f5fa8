// The positional encoding on the backends: the kernel positional_encoding against
// kernels_ref/positional_encoding.hpp on fresh random coordinates (strided destinations whose other columns
// must stay as they were), the same bytes on repeated vk runs, both against the model's double definition
// model::positional_features on a mesh's Laplace–Beltrami coordinates, and bad sizes rejected.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "kernels_ref/positional_encoding.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/check.hpp"
#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/model/positional_encoding.hpp"
#include "support/kernel_harness.hpp"
#include "support/surface_points.hpp"

using namespace ratbody;

namespace {
// rows × stride destination; with `keep`, random initial contents (the columns outside the features must keep
// them), else NaN-poisoned (every column is a feature: stride == features, column 0).
KernelCase pe_case(const PositionalEncodingOp& op, bool keep, uint64_t seed) {
  KernelCase kc;
  kc.inputs = {random_vector(size_t(op.tokens) * op.coords, seed, -1.0f, 1.0f)};
  kc.output_size = size_t(op.rows) * op.stride;
  if (keep) kc.output_init = random_vector(kc.output_size, seed + 1, -5.0f, 5.0f);
  kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) { be.positional_encoding(op, in[0], out); };
  return kc;
}
}  // namespace

TEST(positional_encoding, matches_reference) {
  struct S {
    PositionalEncodingOp op;
    bool keep;
  };
  // The model's f_p and f_b of 64 frames (16 coordinates, 2 frequencies, features after 3 columns), odd sizes,
  // many frequencies (arguments up to 2^9 π), a packed destination.
  for (const S& s : {S{{10, 16, 2, 640, 67, 3}, true}, S{{157, 16, 2, 157 * 64, 67, 3}, true}, S{{7, 5, 3, 20, 40, 4}, true},
                     S{{9, 3, 10, 27, 60, 0}, false}, S{{33, 16, 2, 33, 64, 0}, false}}) {
    const std::string label = "positional_encoding tokens=" + std::to_string(s.op.tokens) + " E=" + std::to_string(s.op.coords) +
                              " L=" + std::to_string(s.op.frequencies) + " rows=" + std::to_string(s.op.rows);
    const KernelCase kc = pe_case(s.op, s.keep, 40 + s.op.rows);
    const std::vector<float> got = test::expect_matches_reference(kc, 1e-10, label);
    test::expect_bitwise_reproducible(kc, label);
    if (s.keep) {  // the other columns are untouched, the features in [−1, 1]
      size_t kept = 0, features = 0;
      for (uint32_t r = 0; r < s.op.rows; ++r)
        for (uint32_t c = 0; c < s.op.stride; ++c) {
          const float v = got[size_t(r) * s.op.stride + c];
          if (c >= s.op.column && c < s.op.column + s.op.features())
            features += std::abs(v) <= 1.0f;
          else
            kept += v == kc.output_init[size_t(r) * s.op.stride + c];
        }
      EXPECT_EQ(kept, size_t(s.op.rows) * (s.op.stride - s.op.features())) << label;
      EXPECT_EQ(features, size_t(s.op.rows) * s.op.features()) << label;
    }
  }
}

// Both backends give model::positional_features (double) to float precision, repeated per frame.
TEST(positional_encoding, equals_the_models_features) {
  const geom::Mesh sphere = geom::icosphere(2, 10.0);
  const auto lb = geom::laplace_beltrami_basis(sphere, 17);
  const model::PositionalEncodingConfig c{16, 2};
  const auto pts = test::random_surface_points(sphere, 40, 3);
  const Eigen::MatrixXd want = model::positional_features(lb.eigenvectors, sphere.F, pts, c);
  const Eigen::MatrixXd phi = model::positional_coordinates(lb.eigenvectors, sphere.F, pts, c);
  ASSERT_EQ(phi.cols(), 16);
  EXPECT_LE(phi.cwiseAbs().maxCoeff(), 1.0);
  std::vector<float> coords;
  for (Eigen::Index p = 0; p < phi.rows(); ++p)
    for (int i = 0; i < 16; ++i) coords.push_back(float(phi(p, i)));
  const uint32_t T = 40, F = 3 + 64, frames = 3;
  for (auto& be : test::both_backends()) {
    Tensor t = be->tensor(coords), dst = be->tensor(size_t(T) * frames * F);
    be->fill(dst, 7.0f);
    be->positional_encoding({T, 16, 2, T * frames, F, 3}, t, dst);
    const std::vector<float> got = be->read(dst);
    double worst = 0;
    for (uint32_t r = 0; r < T * frames; ++r) {
      for (int a = 0; a < 3; ++a) EXPECT_EQ(got[size_t(r) * F + a], 7.0f);
      for (int k = 0; k < 64; ++k) worst = std::max(worst, std::abs(got[size_t(r) * F + 3 + k] - want(r % T, k)));
    }
    EXPECT_LT(worst, 2e-6) << be->name();  // φ̂ rounded to float (|Δφ̂| ≤ 6e-8, × 2π) and float sin/cos
  }
}

TEST(positional_encoding, rejects_bad_sizes) {
  for (auto& be : test::both_backends()) {
    Tensor coords = be->tensor(20), dst = be->tensor(10 * 40);
    be->positional_encoding({4, 5, 2, 10, 40, 3}, coords, dst);  // well formed: runs
    auto message = [&](const PositionalEncodingOp& op, const Tensor& c, Tensor& d) -> std::string {
      try {
        be->positional_encoding(op, c, d);
      } catch (const std::invalid_argument& e) {
        return e.what();
      }
      return "";
    };
    Tensor short_coords = be->tensor(19), short_dst = be->tensor(9 * 40 + 3 + 20 - 1);  // the last row's features end at 383
    EXPECT_NE(message({4, 5, 2, 10, 40, 3}, short_coords, dst).find("coords"), std::string::npos) << be->name();
    EXPECT_NE(message({4, 5, 2, 10, 40, 3}, coords, short_dst).find("dst"), std::string::npos) << be->name();
    EXPECT_NE(message({4, 5, 2, 10, 20, 3}, coords, dst).find("stride"), std::string::npos) << be->name();
    EXPECT_NE(message({0, 5, 2, 10, 40, 3}, coords, dst).find("positive"), std::string::npos) << be->name();
    EXPECT_NE(message({4, 5, 30, 10, 400, 0}, coords, dst).find("frequencies"), std::string::npos) << be->name();
  }
}
