// splat_compact (densification's compaction by a scan, kernels_ref/splat_compact.hpp): vk against the reference and
// against the order written out by hand (survivors in order, then the children in their parents' order) on seeded
// random flags with NaN-poisoned outputs; arrays long enough that the kernel's dispatch is split; three vk runs give
// the same bytes; the ref backend refuses flags and offsets that do not agree; densification on either backend keeps
// at least one Gaussian on every face even when every opacity is below the pruning floor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "ratbody/backend.hpp"
#include "ratbody/splat/train.hpp"
#include "support/vk_fixture.hpp"
#include "test_splat_grid.hpp"

using namespace ratbody;

namespace {

struct Case {
  uint32_t n = 0, cols = 0;
  std::vector<uint32_t> flags;  // 2n: survivors, then children (a child only for a survivor, as densify makes them)
  std::vector<float> src, delta;
  uint32_t rows_out = 0;
};

Case random_case(uint32_t n, uint32_t cols, uint64_t seed, double keep_p = 0.7, double child_p = 0.3) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution keep(keep_p), child(child_p);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Case c;
  c.n = n, c.cols = cols;
  c.flags.assign(2 * size_t(n), 0);
  for (uint32_t i = 0; i < n; ++i) {
    c.flags[i] = keep(rng);
    c.flags[n + i] = c.flags[i] && child(rng);
  }
  for (uint32_t f : c.flags) c.rows_out += f;
  c.src.resize(size_t(n) * cols);
  for (float& x : c.src) x = g(rng);
  c.delta.resize(c.src.size());
  for (float& x : c.delta) x = 0.5f * g(rng);
  return c;
}

// The new set written out directly: survivors in order, then each child (parent, + delta) in its parent's order.
std::vector<float> expected(const Case& c, bool zero_children, bool with_delta) {
  std::vector<float> out;
  for (uint32_t i = 0; i < c.n; ++i)
    if (c.flags[i])
      for (uint32_t k = 0; k < c.cols; ++k) out.push_back(c.src[size_t(i) * c.cols + k]);
  for (uint32_t i = 0; i < c.n; ++i)
    if (c.flags[c.n + i])
      for (uint32_t k = 0; k < c.cols; ++k) {
        const size_t at = size_t(i) * c.cols + k;
        out.push_back(zero_children ? 0.0f : with_delta ? c.src[at] + c.delta[at] : c.src[at]);
      }
  return out;
}

// Scan of the flags and the compaction, both on `be`; dst poisoned with NaN first.
std::vector<float> run_compact(Backend& be, const Case& c, bool zero_children, bool with_delta) {
  const Tensor flags = be.tensor_u32(c.flags), src = be.tensor(c.src), delta = be.tensor(c.delta);
  Tensor offsets = be.tensor(2 * size_t(c.n) + 1), dst = be.tensor(std::max<size_t>(1, size_t(c.rows_out) * c.cols));
  be.fill(dst, std::numeric_limits<float>::quiet_NaN());
  be.splat_scan(SplatScanOp{2 * c.n}, flags, nullptr, offsets);
  SplatCompactOp op;
  op.n = c.n, op.cols = c.cols, op.rows_out = c.rows_out, op.zero_children = zero_children;
  be.splat_compact(op, src, flags, offsets, with_delta ? &delta : nullptr, dst);
  std::vector<float> out = be.read(dst);
  out.resize(size_t(c.rows_out) * c.cols);
  return out;
}

bool same_bytes(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(SplatCompact, VkAndReferenceWriteTheNewSetInOrder) {
  struct Shape {
    uint32_t n, cols;
    double keep_p, child_p;
  };
  // Including all pruned but one child-free survivor mix, all kept with every child, and a single Gaussian.
  const Shape shapes[] = {{1, 3, 1.0, 1.0}, {257, 1, 0.7, 0.3}, {1000, 3, 0.5, 0.5}, {4099, 4, 0.9, 0.1},
                          {3000, 9, 1.0, 1.0}, {777, 7, 0.05, 0.9}};
  uint64_t seed = 1;
  for (const Shape& s : shapes)
    for (int mode = 0; mode < 3; ++mode) {
      const Case c = random_case(s.n, s.cols, seed++, s.keep_p, s.child_p);
      const bool zero = mode == 2, with_delta = mode == 1;
      const std::vector<float> want = expected(c, zero, with_delta);
      auto vk = test::vk_backend(), ref = test::ref_backend();
      const std::vector<float> a = run_compact(*vk, c, zero, with_delta), b = run_compact(*ref, c, zero, with_delta);
      for (float x : a) ASSERT_FALSE(std::isnan(x)) << "vk left a poisoned output, n " << s.n << " mode " << mode;
      EXPECT_TRUE(same_bytes(a, want)) << "vk, n " << s.n << " cols " << s.cols << " mode " << mode;
      EXPECT_TRUE(same_bytes(b, want)) << "ref, n " << s.n << " cols " << s.cols << " mode " << mode;
    }
}

// 2n entries above 65535 workgroups of 64 (4,194,240 invocations): the kernel runs in two dispatches.
TEST(SplatCompact, LongArraysSplitTheDispatchAndRunTheSameThreeTimes) {
  const Case c = random_case(2'200'000, 1, 99, 0.8, 0.6);
  ASSERT_GT(2ull * c.n, 65535ull * 64);
  const std::vector<float> want = expected(c, false, true);
  std::vector<float> first;
  for (int run = 0; run < 3; ++run) {
    auto vk = test::vk_backend();
    const std::vector<float> a = run_compact(*vk, c, false, true);
    if (run == 0) {
      first = a;
      size_t nan = 0;
      for (float x : a) nan += std::isnan(x);
      EXPECT_EQ(nan, 0u);
      EXPECT_TRUE(same_bytes(a, want)) << "vk differs from the order written out";
    } else {
      EXPECT_TRUE(same_bytes(a, first)) << "vk run " << run << " differs from run 0";
    }
  }
  auto ref = test::ref_backend();
  EXPECT_TRUE(same_bytes(run_compact(*ref, c, false, true), want));
}

TEST(SplatCompact, ReferenceRefusesFlagsAndOffsetsThatDisagree) {
  auto be = test::ref_backend();
  const std::vector<float> rows = {1, 2, 3};
  const Tensor src = be->tensor(rows);
  Tensor dst = be->tensor(6);
  auto attempt = [&](std::vector<uint32_t> flags, std::vector<uint32_t> offsets, uint32_t rows_out) {
    SplatCompactOp op;
    op.n = 3, op.cols = 1, op.rows_out = rows_out;
    const Tensor f = be->tensor_u32(flags), o = be->tensor_u32(offsets);
    be->splat_compact(op, src, f, o, nullptr, dst);
  };
  EXPECT_NO_THROW(attempt({1, 0, 1, 0, 1, 0}, {0, 1, 1, 2, 2, 3, 3}, 3));
  EXPECT_THROW(attempt({2, 0, 1, 0, 1, 0}, {0, 2, 2, 3, 3, 4, 4}, 4), std::invalid_argument);  // a flag of 2
  EXPECT_THROW(attempt({1, 0, 1, 0, 1, 0}, {0, 1, 2, 2, 2, 3, 3}, 3), std::invalid_argument);  // not the scan
  EXPECT_THROW(attempt({1, 0, 1, 0, 1, 0}, {0, 1, 1, 2, 2, 3, 3}, 2), std::invalid_argument);  // rows_out
  SplatCompactOp op;
  op.n = 3, op.cols = 1, op.rows_out = 3;
  const Tensor f = be->tensor_u32(std::vector<uint32_t>{1, 1, 1, 0, 0, 0}), o = be->tensor_u32(std::vector<uint32_t>{0, 1, 2, 3, 3, 3, 3});
  Tensor small = be->tensor(2);
  EXPECT_THROW(be->splat_compact(op, src, f, o, nullptr, small), std::invalid_argument);  // dst too small
  EXPECT_THROW(be->splat_compact(op, src, f, o, nullptr, const_cast<Tensor&>(src)), std::invalid_argument);  // alias
}

// Every opacity below the pruning floor: each face still keeps one Gaussian (its most opaque), on both backends,
// and the children of the grown ones come on top.
TEST(SplatCompact, DensificationKeepsAGaussianOnEveryFace) {
  const test::GridMesh grid = test::grid_mesh();
  const std::vector<splat::SplatFrame> frames = {{grid.V, Eigen::VectorXd::Zero(2)}};
  splat::BindingInit init;
  init.per_face = 3, init.opacity = 0.1, init.seed = 4;
  const splat::BoundGaussians start = splat::init_binding(static_cast<int>(grid.F.rows()), 2, init);
  for (auto& be : test::both_backends()) {
    std::vector<splat::SplatView> views(1);
    views[0].camera = test::look_at_origin({0, -60, 90}, 32, 24, 30);
    views[0].image.assign(32 * 24 * 3, 0.5f);
    views[0].name = "grey";
    splat::SplatTrainOptions o;
    o.iterations = 4;
    o.densify.from = 1, o.densify.until = 3, o.densify.every = 1;
    o.densify.prune_opacity = 0.9, o.densify.grow_fraction = 0.1;
    splat::SplatTrainer t(*be, grid.F, static_cast<int>(grid.V.rows()), start, o);
    int rounds = 0;
    for (int i = 0; i < o.iterations; ++i) rounds += t.step(frames, views).densified;
    EXPECT_EQ(rounds, 2) << be->name();
    const splat::SplatModel m = t.model();
    std::vector<int> per_face(grid.F.rows(), 0);
    for (int i = 0; i < m.gaussians.size(); ++i) ++per_face[m.gaussians.face[i]];
    for (size_t f = 0; f < per_face.size(); ++f) EXPECT_GE(per_face[f], 1) << be->name() << " face " << f;
    EXPECT_LT(m.gaussians.size(), start.size()) << be->name() << ": the transparent Gaussians were pruned";
    EXPECT_GE(m.gaussians.size(), grid.F.rows()) << be->name();
  }
}

}  // namespace
