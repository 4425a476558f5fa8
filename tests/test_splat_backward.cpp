// The rasteriser's backward: splat_rasterize_backward and splat_gather against kernels_ref on identical intersection
// lists (NaN-poisoned outputs), also on a tile of 40000 intersections, the whole render_backward vk against ref, the
// reference's backward against central differences of the double render, and reproducibility: three vk runs, and
// LP_NUM_THREADS 1 and 2, give the same bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "ratbody/check.hpp"
#include "support/vk_fixture.hpp"
#include "test_splat_scene.hpp"

using namespace ratbody;
using namespace ratbody::test;

namespace {

SplatRasterizeOp raster_op(const SplatScene& s, const DoubleRender& r, const std::array<float, 3>& bg) {
  SplatRasterizeOp op;
  op.width = s.camera.width, op.height = s.camera.height, op.intersections = r.m;
  for (int k = 0; k < 3; ++k) op.background[k] = bg[k];
  for (uint32_t t = 0; t < r.cam.tiles(); ++t) op.max_tile_len = std::max(op.max_tile_len, r.ranges[2 * t + 1] - r.ranges[2 * t]);
  return op;
}

std::vector<float> backward_slots(Backend& be, const SplatScene& s, const DoubleRender& r, const std::vector<float>& d_image,
                                  const std::array<float, 3>& bg) {
  const SplatRasterizeOp op = raster_op(s, r, bg);
  Tensor proj = be.tensor(to_float(r.proj)), ranges = be.tensor_u32(r.ranges), sg = be.tensor_u32(r.sorted_gaussian);
  Tensor T = be.tensor(to_float(r.final_T)), last = be.tensor_u32(r.last), d = be.tensor(d_image);
  Tensor slots = be.tensor(size_t(kSplatRecordFloats) * r.m);
  be.fill(slots, std::numeric_limits<float>::quiet_NaN());
  be.splat_rasterize_backward(op, proj, ranges, sg, T, last, d, slots);
  return be.read(slots);
}

void expect_matches(const std::vector<float>& got, const std::vector<float>& want, double tol, const std::string& label) {
  size_t nan = 0;
  for (float v : got) nan += std::isnan(v);
  EXPECT_EQ(nan, 0u) << label;
  EXPECT_LE(normalised_error(got, want), tol) << label;
  double norm = 0;
  for (float v : want) norm += double(v) * v;
  EXPECT_GT(norm, 0.0) << label;
}

TEST(SplatRasterizeBackward, VkMatchesReferenceOnIdenticalLists) {
  for (uint64_t seed : {1u, 2u}) {
    const auto s = splat_scene(3000, seed, splat_camera(150, 110, 140.0));
    const DoubleRender r = render_double(s);
    const std::array<float, 3> bg = {0.3f, 0.6f, 0.1f};
    const std::vector<float> d = random_vector(3 * size_t(s.camera.width) * s.camera.height, seed + 10);
    auto vk = vk_backend();
    auto rf = ref_backend();
    expect_matches(backward_slots(*vk, s, r, d, bg), backward_slots(*rf, s, r, d, bg), 1e-8, "seed " + std::to_string(seed));
  }
}

TEST(SplatRasterizeBackward, LongTileListOverManyDispatches) {
  // 5000 Gaussians over one tile: the backward walks 5 dispatches of 1024 entries.
  auto s = splat_scene(5000, 4, splat_camera(16, 16, 30.0), 4.0, 0.5, 2.0, 0.006, 0.02, 400, 800);
  const DoubleRender r = render_double(s);
  ASSERT_GT(r.m, 4096u);
  const std::vector<float> d = random_vector(3 * 16 * 16, 5);
  auto vk = vk_backend();
  auto rf = ref_backend();
  expect_matches(backward_slots(*vk, s, r, d, {0, 0, 0}), backward_slots(*rf, s, r, d, {0, 0, 0}), 1e-8, "one tile");
}

TEST(SplatGather, VkMatchesReference) {
  const auto s = splat_scene(3000, 3, splat_camera(150, 110, 140.0));
  const DoubleRender r = render_double(s);
  const std::vector<float> slots = random_vector(size_t(kSplatRecordFloats) * r.m, 6);
  std::vector<float> out[2];
  int k = 0;
  for (auto& be : both_backends()) {
    Tensor order = be->tensor_u32(r.order), offsets = be->tensor_u32(r.offsets), so = be->tensor_u32(r.slot_of),
           sl = be->tensor(slots), g = be->tensor(size_t(kSplatRecordFloats) * s.n);
    be->fill(g, std::numeric_limits<float>::quiet_NaN());
    be->splat_gather({s.n, r.m}, order, offsets, so, sl, g);
    out[k++] = be->read(g);
  }
  expect_matches(out[0], out[1], 1e-12, "gather");
}

struct Grads {
  std::vector<float> means, covs, opacity, colour;
};
Grads backward(Backend& be, const SplatScene& s, const std::vector<float>& d, const splat::RenderOptions& opt) {
  const auto g = upload(be, s);
  const auto fw = splat::render(be, s.camera, g, opt);
  const auto gr = splat::render_backward(be, s.camera, g, opt, fw, be.tensor(d));
  return {be.read(gr.means), be.read(gr.covs), be.read(gr.opacity), be.read(gr.colour)};
}

TEST(SplatRenderBackward, VkMatchesReference) {
  // Means away from the edges so float and double agree on every box.
  const auto s = splat_scene(3000, 31, splat_camera(200, 150, 180.0), 20.0);
  const splat::RenderOptions opt{{0.2f, 0.3f, 0.4f}};
  const std::vector<float> d = random_vector(3 * 200 * 150, 32);
  auto vk = vk_backend();
  auto rf = ref_backend();
  const Grads a = backward(*vk, s, d, opt), b = backward(*rf, s, d, opt);
  expect_matches(a.means, b.means, 1e-6, "means");
  expect_matches(a.covs, b.covs, 1e-6, "covs");
  expect_matches(a.opacity, b.opacity, 1e-6, "opacity");
  expect_matches(a.colour, b.colour, 1e-6, "colour");
}

// The forward's 40000-entry tile (test_splat_rasterize.cpp): the backward walks it in 40 dispatches of 1024 from the
// tile's largest last contributor, and the entries past 32768 get their gradients.
TEST(SplatRasterizeBackward, TileWithMoreThan32768Intersections) {
  const auto s = one_tile_scene(40000);
  const DoubleRender r = render_double(s);
  ASSERT_EQ(r.m, 40000u);
  size_t deep = 0;
  for (uint32_t last : r.last) deep += last > 32768u;
  ASSERT_GE(deep, 16u) << "pixels whose last contributor is past entry 32768";
  const std::vector<float> d = random_vector(3 * 48 * 40, 8);
  auto vk = vk_backend();
  auto rf = ref_backend();
  const std::vector<float> got = backward_slots(*vk, s, r, d, {0, 0, 0});
  expect_matches(got, backward_slots(*rf, s, r, d, {0, 0, 0}), 1e-8, "one tile");
  // One intersection per Gaussian in one tile: slot e is entry e of the tile's list.
  size_t deep_slots = 0;
  for (size_t e = 32768; e < r.m; ++e)
    for (int k = 0; k < kSplatRecordFloats; ++k) deep_slots += got[kSplatRecordFloats * e + k] != 0.0f ? 1 : 0;
  EXPECT_GT(deep_slots, 0u) << "no gradient reached the entries past 32768";
  // And the whole backward on vk (its sorts and gather of the 40000 intersections included) against ref.
  const Grads a = backward(*vk, s, d, {}), b = backward(*rf, s, d, {});
  expect_matches(a.means, b.means, 1e-6, "means");
  expect_matches(a.opacity, b.opacity, 1e-6, "opacity");
  expect_matches(a.colour, b.colour, 1e-6, "colour");
}

// Central differences of L = Σ w·image of the double render, on a smooth scene: opacities well above 1/255 and below
// 0.99, few enough Gaussians that T stays above 1e-4, nothing near the image edge or the near plane.
TEST(SplatRenderBackward, ReferenceMatchesCentralDifferences) {
  auto s = splat_scene(14, 41, splat_camera(64, 48, 60.0), 16.0, 4.0, 9.0, 0.3, 0.6, 250, 400);
  const std::array<float, 3> bg = {0.1f, 0.4f, 0.7f};
  const std::vector<float> wf = random_vector(3 * 64 * 48, 42);
  const std::vector<double> w(wf.begin(), wf.end());
  const DoubleRender r = render_double(s, bg);
  const DoubleGrads g = render_backward_double(s, r, w, bg);
  auto loss = [&]() {
    const DoubleRender q = render_double(s, bg);
    double l = 0;
    for (size_t k = 0; k < w.size(); ++k) l += w[k] * q.image[k];
    return l;
  };
  auto check = [&](std::vector<double>& param, const std::vector<double>& grad, const char* name) {
    double worst = 0, scale = 0;
    for (double v : grad) scale = std::max(scale, std::abs(v));
    for (size_t k = 0; k < param.size(); ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(param[k])), keep = param[k];
      param[k] = keep + h;
      const double lp = loss();
      param[k] = keep - h;
      const double lm = loss();
      param[k] = keep;
      worst = std::max(worst, std::abs((lp - lm) / (2 * h) - grad[k]));
    }
    EXPECT_LE(worst, 1e-4 * scale) << name << " (largest gradient " << scale << ")";
    EXPECT_GT(scale, 0.0) << name;
  };
  check(s.means, g.means, "means");
  check(s.covs, g.covs, "covs");
  check(s.opacity, g.opacity, "opacity");
  check(s.colour, g.colour, "colour");
}

// The bytes of a forward and backward on vk, as text (for the runs under other thread counts).
std::string render_bytes_hash() {
  const auto s = splat_scene(4000, 51, splat_camera(160, 120, 150.0));
  const std::vector<float> d = random_vector(3 * 160 * 120, 52);
  auto vk = vk_backend();
  const Grads g = backward(*vk, s, d, {{0.1f, 0.1f, 0.1f}});
  const auto fw = splat::render(*vk, s.camera, upload(*vk, s));
  const std::vector<float> img = vk->read(fw.image);
  uint64_t h = 1469598103934665603ull;
  for (const auto* v : {&img, &g.means, &g.covs, &g.opacity, &g.colour})
    for (float f : *v) {
      uint32_t b;
      std::memcpy(&b, &f, 4);
      h = (h ^ b) * 1099511628211ull;
    }
  return std::to_string(h);
}

TEST(SplatRenderBackward, ThreeVkRunsGiveTheSameBytes) {
  const std::string a = render_bytes_hash();
  EXPECT_EQ(a, render_bytes_hash());
  EXPECT_EQ(a, render_bytes_hash());
}

// Run by the test below in a child process with LP_NUM_THREADS set: writes the hash where it is told.
TEST(SplatRenderBackward, WriteHashForChild) {
  const char* out = std::getenv("RATBODY_SPLAT_HASH_OUT");
  if (!out) GTEST_SKIP() << "run by LpNumThreadsOneAndTwoGiveTheSameBytes";
  std::ofstream(out) << render_bytes_hash();
}

TEST(SplatRenderBackward, LpNumThreadsOneAndTwoGiveTheSameBytes) {
  if (std::getenv("RATBODY_SPLAT_HASH_OUT")) GTEST_SKIP();
  char exe[4096];
  const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
  ASSERT_GT(len, 0);
  exe[len] = 0;
  std::string hashes[2];
  for (int threads : {1, 2}) {
    const std::string file = testing::TempDir() + "splat_hash_" + std::to_string(getpid()) + "_" + std::to_string(threads);
    const std::string cmd = "LP_NUM_THREADS=" + std::to_string(threads) + " RATBODY_SPLAT_HASH_OUT=" + file + " '" + exe +
                            "' --gtest_filter=SplatRenderBackward.WriteHashForChild > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    hashes[threads - 1] = ss.str();
    std::remove(file.c_str());
    ASSERT_FALSE(hashes[threads - 1].empty());
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(hashes[0], render_bytes_hash()) << "this process (LP_NUM_THREADS " << (std::getenv("LP_NUM_THREADS") ? std::getenv("LP_NUM_THREADS") : "unset") << ")";
}

}  // namespace
