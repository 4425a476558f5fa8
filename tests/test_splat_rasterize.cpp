// splat_rasterize: the kernel against kernels_ref/splat_rasterize.hpp on identical intersection lists (NaN-poisoned
// outputs), a tile with more than 32768 intersections, the whole render vk against ref, and three vk renders give
// the same bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "ratbody/check.hpp"
#include "support/vk_fixture.hpp"
#include "test_splat_scene.hpp"

using namespace ratbody;
using namespace ratbody::test;

namespace {

struct Raster {
  std::vector<float> image, T;
  std::vector<uint32_t> last;
};

// Both backends blend the same lists (from the double reference's render, records rounded to float).
Raster rasterize(Backend& be, const SplatScene& s, const DoubleRender& r, const std::array<float, 3>& bg) {
  SplatRasterizeOp op;
  op.width = s.camera.width, op.height = s.camera.height, op.intersections = r.m;
  for (int k = 0; k < 3; ++k) op.background[k] = bg[k];
  for (uint32_t t = 0; t < r.cam.tiles(); ++t) op.max_tile_len = std::max(op.max_tile_len, r.ranges[2 * t + 1] - r.ranges[2 * t]);
  const size_t np = size_t(op.width) * op.height;
  Tensor proj = be.tensor(to_float(r.proj)), ranges = be.tensor_u32(r.ranges), sg = be.tensor_u32(r.sorted_gaussian);
  Tensor image = be.tensor(3 * np), T = be.tensor(np), last = be.tensor(np);
  for (Tensor* t : {&image, &T, &last}) be.fill(*t, std::numeric_limits<float>::quiet_NaN());
  be.splat_rasterize(op, proj, ranges, sg, image, T, last);
  return {be.read(image), be.read(T), be.read_u32(last)};
}

void expect_close(const Raster& a, const Raster& b, const std::string& label, double tol = 1e-9) {
  size_t nan = 0;
  for (float v : a.image) nan += std::isnan(v);
  for (float v : a.T) nan += std::isnan(v);
  for (uint32_t w : a.last) nan += w == 0x7fc00000u;
  EXPECT_EQ(nan, 0u) << label;
  EXPECT_LE(normalised_error(a.image, b.image), tol) << label;
  EXPECT_LE(normalised_error(a.T, b.T), tol) << label;
  size_t diff = 0;
  for (size_t q = 0; q < a.last.size(); ++q) diff += a.last[q] != b.last[q];
  // A Gaussian right at α = 1/255 or T = 1e-4 may be taken in double and not in float (rare).
  EXPECT_LE(diff, a.last.size() / 200 + 1) << label << ": last contributors differ";
  double norm = 0;
  for (float v : b.image) norm += double(v) * v;
  EXPECT_GT(norm, 0.0) << label;
}

TEST(SplatRasterize, VkMatchesReferenceOnIdenticalLists) {
  for (uint64_t seed : {1u, 2u}) {
    const auto s = splat_scene(4000, seed, splat_camera(170, 130, 160.0));
    const DoubleRender r = render_double(s);
    const std::array<float, 3> bg = {0.2f, 0.5f, 0.9f};
    auto vk = vk_backend();
    auto rf = ref_backend();
    expect_close(rasterize(*vk, s, r, bg), rasterize(*rf, s, r, bg), "seed " + std::to_string(seed));
  }
}

TEST(SplatRasterize, TileWithMoreThan32768Intersections) {
  const auto s = one_tile_scene(40000);
  const DoubleRender r = render_double(s);
  const uint32_t t = 1 * r.cam.tiles_x() + 1;
  ASSERT_EQ(r.ranges[2 * t + 1] - r.ranges[2 * t], 40000u);
  ASSERT_EQ(r.m, 40000u);
  // Blended Gaussians deep in the list: some pixel's last contributor is past 32768.
  size_t deep = 0;
  for (size_t q = 0; q < r.last.size(); ++q) deep += r.last[q] > 32768u;
  EXPECT_GE(deep, 16u) << "pixels whose last contributor is past entry 32768";
  auto vk = vk_backend();
  auto rf = ref_backend();
  expect_close(rasterize(*vk, s, r, {0, 0, 0}), rasterize(*rf, s, r, {0, 0, 0}), "one tile", 1e-8);
  // And the whole render on vk (its sort of 40000 intersections included) against ref.
  const auto gv = upload(*vk, s);
  const auto gr = upload(*rf, s);
  const auto ov = splat::render(*vk, s.camera, gv), orf = splat::render(*rf, s.camera, gr);
  EXPECT_EQ(ov.intersections, 40000u);
  EXPECT_LE(normalised_error(vk->read(ov.image), rf->read(orf.image)), 1e-8);
}

TEST(SplatRender, VkMatchesReference) {
  const auto s = splat_scene(6000, 21, splat_camera(240, 180, 220.0));
  auto vk = vk_backend();
  auto rf = ref_backend();
  const splat::RenderOptions opt{{0.1f, 0.2f, 0.3f}};
  const auto ov = splat::render(*vk, s.camera, upload(*vk, s), opt);
  const auto orf = splat::render(*rf, s.camera, upload(*rf, s), opt);
  // The lists may differ where a box edge falls on the other side of a tile boundary (float against double).
  EXPECT_NEAR(double(ov.intersections), double(orf.intersections), 0.002 * orf.intersections);
  EXPECT_LE(normalised_error(vk->read(ov.image), rf->read(orf.image)), 1e-7);
  EXPECT_LE(normalised_error(vk->read(ov.final_T), rf->read(orf.final_T)), 1e-7);
  // The reference backend against the double composition in the test.
  const DoubleRender r = render_double(s, opt.background);
  EXPECT_LE(normalised_error(rf->read(orf.image), to_float(r.image)), 1e-10);
}

TEST(SplatRender, ThreeVkRunsGiveTheSameBytes) {
  const auto s = splat_scene(6000, 22, splat_camera(240, 180, 220.0));
  std::vector<float> first[3];
  for (int run = 0; run < 3; ++run) {
    auto vk = vk_backend();
    const auto o = splat::render(*vk, s.camera, upload(*vk, s));
    const std::vector<float> got[3] = {vk->read(o.image), vk->read(o.final_T), vk->read(o.last_contributor)};
    for (int k = 0; k < 3; ++k) {
      if (run == 0)
        first[k] = got[k];
      else
        ASSERT_EQ(0, std::memcmp(first[k].data(), got[k].data(), got[k].size() * 4)) << "run " << run << " output " << k;
    }
  }
}

TEST(SplatRender, EmptyAndFullyCulledScenesGiveTheBackground) {
  auto s = splat_scene(50, 3, splat_camera(40, 30, 40.0));
  for (uint32_t i = 0; i < s.n; ++i) s.opacity[i] = 0.001;  // below 1/255: all culled
  for (auto& be : both_backends()) {
    const auto o = splat::render(*be, s.camera, upload(*be, s), {{0.25f, 0.5f, 0.75f}});
    EXPECT_EQ(o.intersections, 0u);
    const auto img = be->read(o.image);
    for (size_t q = 0; q < img.size(); ++q) ASSERT_EQ(img[q], 0.25f * float(1 + q % 3)) << be->name();
    splat::GaussiansWorld none{0, be->tensor(0), be->tensor(0), be->tensor(0), be->tensor(0)};
    const auto o2 = splat::render(*be, s.camera, none);
    for (float v : be->read(o2.image)) ASSERT_EQ(v, 0.0f);
  }
}

}  // namespace
