// The rasteriser's bookkeeping kernels: splat_scan, splat_sort (the radix passes: splat_sort_count, then
// splat_scan over the digit counts, then splat_sort_scatter), splat_expand, splat_tile_ranges against
// kernels_ref/splat_sort.hpp word for word, NaN-poisoned outputs; the whole render's sorted list is exactly
// std::stable_sort's order on (tile, depth bits, id).
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <tuple>

#include "support/vk_fixture.hpp"
#include "test_splat_scene.hpp"

using namespace ratbody;
using namespace ratbody::test;

namespace {

std::vector<uint32_t> random_words(size_t n, uint64_t seed, uint32_t mod) {
  std::mt19937_64 rng(seed);
  std::vector<uint32_t> w(n);
  for (auto& v : w) v = mod ? uint32_t(rng() % mod) : uint32_t(rng());
  return w;
}

Tensor poisoned(Backend& be, size_t n) {
  Tensor t = be.tensor(n);
  be.fill(t, std::numeric_limits<float>::quiet_NaN());
  return t;
}

TEST(SplatScan, VkMatchesReference) {
  // 1, one chunk, a few chunks, and enough for two levels of chunk sums (> 256² words).
  for (uint32_t n : {1u, 255u, 256u, 1000u, 70001u}) {
    const auto in = random_words(n, n, 9);
    std::vector<uint32_t> perm(n);
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), std::mt19937_64(n + 1));
    for (bool indexed : {false, true}) {
      std::vector<uint32_t> got[2];
      int k = 0;
      for (auto& be : both_backends()) {
        Tensor t = be->tensor_u32(in), ix = be->tensor_u32(perm), out = poisoned(*be, n + 1);
        be->splat_scan({n}, t, indexed ? &ix : nullptr, out);
        got[k++] = be->read_u32(out);
      }
      EXPECT_EQ(got[0], got[1]) << "n " << n << (indexed ? " indexed" : "");
    }
  }
}

TEST(SplatSort, RadixSortIsStdStableSort) {
  for (auto [n, bits, mod] : {std::tuple{1000u, 32u, 0u}, std::tuple{70001u, 32u, 5000u}, std::tuple{5000u, 11u, 1200u},
                              std::tuple{257u, 4u, 16u}, std::tuple{40000u, 1u, 2u}}) {
    const auto keys = random_words(n, n + bits, mod);
    std::vector<uint32_t> vals = random_words(n, n * 3, 0);
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
    for (bool with_values : {false, true}) {
      auto vk = vk_backend();
      Tensor k = vk->tensor_u32(keys), v = vk->tensor_u32(vals), ko = poisoned(*vk, n), vo = poisoned(*vk, n);
      vk->splat_sort({n, bits}, k, with_values ? &v : nullptr, ko, vo);
      const auto gk = vk->read_u32(ko), gv = vk->read_u32(vo);
      size_t bad = 0;
      for (uint32_t i = 0; i < n; ++i)
        bad += gk[i] != keys[order[i]] || gv[i] != (with_values ? vals[order[i]] : order[i]);
      EXPECT_EQ(bad, 0u) << "n " << n << " bits " << bits << (with_values ? " with values" : "");
    }
  }
}

TEST(SplatExpandAndTileRanges, VkMatchesReference) {
  const auto s = splat_scene(3000, 5, splat_camera(200, 150, 180.0));
  const DoubleRender r = render_double(s);
  ASSERT_GT(r.m, 3000u);
  const uint32_t tiles = r.cam.tiles();
  std::vector<uint32_t> tile[2], gauss[2], ranges[2], sg[2], slot[2];
  int q = 0;
  for (auto& be : both_backends()) {
    Tensor rect = be->tensor_u32(r.rect), order = be->tensor_u32(r.order), offsets = be->tensor_u32(r.offsets);
    Tensor t = poisoned(*be, r.m), g = poisoned(*be, r.m);
    be->splat_expand({r.n, r.cam.tiles_x(), r.m}, rect, order, offsets, t, g);
    tile[q] = be->read_u32(t), gauss[q] = be->read_u32(g);
    Tensor st = be->tensor(r.m), sv = be->tensor(r.m);
    be->splat_sort({r.m, 11}, t, nullptr, st, sv);
    Tensor rg = poisoned(*be, 2 * tiles), sgt = poisoned(*be, r.m), so = poisoned(*be, r.m);
    be->splat_tile_ranges({r.m, tiles}, st, sv, g, rg, sgt, so);
    ranges[q] = be->read_u32(rg), sg[q] = be->read_u32(sgt), slot[q] = be->read_u32(so);
    ++q;
  }
  EXPECT_EQ(tile[0], tile[1]);
  EXPECT_EQ(gauss[0], gauss[1]);
  EXPECT_EQ(ranges[0], ranges[1]);
  EXPECT_EQ(sg[0], sg[1]);
  EXPECT_EQ(slot[0], slot[1]);
  EXPECT_EQ(ranges[1], r.ranges);
  EXPECT_EQ(sg[1], r.sorted_gaussian);
}

// The sorted intersections of a vk render are std::stable_sort's order of the (tile, Gaussian) pairs on
// (tile, depth bits, id), with the depth bits and boxes the render computed.
TEST(SplatSort, RenderOrderIsStableSortOnTileDepthId) {
  auto s = splat_scene(5000, 9, splat_camera(320, 240, 280.0));
  // Equal depths for some pairs: the id must break the tie.
  for (uint32_t i = 0; i + 1 < s.n; i += 50)
    for (int k = 0; k < 3; ++k) s.means[3 * (i + 1) + k] = s.means[3 * i + k];
  auto vk = vk_backend();
  const auto g = upload(*vk, s);
  const auto out = splat::render(*vk, s.camera, g);
  const auto rect = vk->read_u32(out.rect);
  const auto proj = vk->read(out.projected);
  const auto count = vk->read_u32(out.tile_count);
  const uint32_t tiles_x = camera_op(s.camera).tiles_x();
  std::vector<std::tuple<uint32_t, uint32_t, uint32_t>> want;
  for (uint32_t i = 0; i < s.n; ++i) {
    if (count[i] == 0) continue;
    const uint32_t depth = std::bit_cast<uint32_t>(proj[kSplatRecordFloats * i + 9]);
    for (uint32_t ty = rect[4 * i + 1]; ty < rect[4 * i + 3]; ++ty)
      for (uint32_t tx = rect[4 * i]; tx < rect[4 * i + 2]; ++tx) want.push_back({ty * tiles_x + tx, depth, i});
  }
  std::stable_sort(want.begin(), want.end());
  ASSERT_EQ(want.size(), out.intersections);
  const auto sg = vk->read_u32(out.sorted_gaussian);
  const auto ranges = vk->read_u32(out.tile_ranges);
  size_t bad = 0;
  for (size_t e = 0; e < want.size(); ++e) {
    const uint32_t t = std::get<0>(want[e]);
    bad += sg[e] != std::get<2>(want[e]) || e < ranges[2 * t] || e >= ranges[2 * t + 1];
  }
  EXPECT_EQ(bad, 0u);
}

}  // namespace
