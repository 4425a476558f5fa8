// splat_project and splat_project_backward: the kernels against kernels_ref/splat_project.hpp on seeded random
// scenes (Gaussians off screen, behind the near plane, clamped, faint) with NaN-poisoned outputs; the reference's
// backward against central differences in double; bad input.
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

constexpr uint32_t kPoisonWord = 0x7fc00000u;  // the bits of the NaN the outputs are filled with

struct Projected {
  std::vector<float> proj;
  std::vector<uint32_t> rect, key, count;
};

Projected project(Backend& be, const SplatScene& s) {
  const auto g = upload(be, s);
  Tensor proj = be.tensor(kSplatRecordFloats * s.n), rect = be.tensor(4 * s.n), key = be.tensor(s.n), count = be.tensor(s.n);
  for (Tensor* t : {&proj, &rect, &key, &count}) be.fill(*t, std::numeric_limits<float>::quiet_NaN());
  be.splat_project({s.n, camera_op(s.camera)}, g.means, g.covs, g.opacity, g.colour, proj, rect, key, count);
  return {be.read(proj), be.read_u32(rect), be.read_u32(key), be.read_u32(count)};
}

TEST(SplatProject, VkMatchesReferenceOnRandomScenes) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto s = splat_scene(3001, seed, splat_camera(200, 150, 180.0));
    auto vk = vk_backend();
    auto rf = ref_backend();
    const Projected a = project(*vk, s), b = project(*rf, s);
    size_t nan = 0, culled = 0, box_diff = 0;
    for (float v : a.proj) nan += std::isnan(v);
    for (uint32_t w : a.rect) nan += w == kPoisonWord;
    for (uint32_t w : a.key) nan += w == kPoisonWord;
    for (uint32_t w : a.count) nan += w == kPoisonWord;
    EXPECT_EQ(nan, 0u) << "outputs left unwritten";
    for (uint32_t i = 0; i < s.n; ++i) {
      culled += b.count[i] == 0;
      bool same = a.count[i] == b.count[i];
      for (int k = 0; k < 4; ++k) same = same && a.rect[4 * i + k] == b.rect[4 * i + k];
      box_diff += !same;
    }
    // Culled Gaussians of every kind exist, most are kept.
    EXPECT_GT(culled, s.n / 20) << "seed " << seed;
    EXPECT_LT(culled, s.n * 7 / 10) << "seed " << seed;
    // A box edge may fall on the other side of a tile boundary in float (rare).
    EXPECT_LE(box_diff, s.n / 500) << "seed " << seed;
    // Records compared where both kept the Gaussian with the same box.
    std::vector<float> pa, pb;
    for (uint32_t i = 0; i < s.n; ++i)
      if (a.count[i] == b.count[i] && b.count[i] > 0)
        for (uint32_t k = 0; k < kSplatRecordFloats; ++k)
          pa.push_back(a.proj[kSplatRecordFloats * i + k]), pb.push_back(b.proj[kSplatRecordFloats * i + k]);
    EXPECT_LE(normalised_error(pa, pb), 1e-10) << "seed " << seed;
    size_t key_off = 0;
    for (uint32_t i = 0; i < s.n; ++i)
      if (b.count[i] > 0 && a.count[i] > 0) {
        float fa, fb;
        std::memcpy(&fa, &a.key[i], 4), std::memcpy(&fb, &b.key[i], 4);
        key_off += std::abs(fa - fb) > 1e-5f * fb;
      }
      else EXPECT_EQ(a.key[i] == 0xffffffffu, a.count[i] == 0);
    EXPECT_EQ(key_off, 0u);
  }
}

// Projection backward, both backends on the same 2D gradient records: vk against ref.
TEST(SplatProjectBackward, VkMatchesReference) {
  const auto s = splat_scene(2000, 7, splat_camera(200, 150, 180.0));
  auto rf = ref_backend();
  const Projected b = project(*rf, s);
  const std::vector<float> g2 = random_vector(kSplatRecordFloats * s.n, 8);
  std::vector<std::vector<float>> out[2];
  int k = 0;
  for (auto& be : both_backends()) {
    const auto g = upload(*be, s);
    Tensor count = be->tensor_u32(b.count), grad2d = be->tensor(g2);
    Tensor dm = be->tensor(3 * s.n), dc = be->tensor(6 * s.n), dop = be->tensor(s.n), dcol = be->tensor(3 * s.n);
    for (Tensor* t : {&dm, &dc, &dop, &dcol}) be->fill(*t, std::numeric_limits<float>::quiet_NaN());
    be->splat_project_backward({s.n, camera_op(s.camera)}, g.means, g.covs, count, grad2d, dm, dc, dop, dcol);
    out[k++] = {be->read(dm), be->read(dc), be->read(dop), be->read(dcol)};
  }
  const char* names[] = {"means", "covs", "opacity", "colour"};
  for (int q = 0; q < 4; ++q) {
    size_t nan = 0;
    for (float v : out[0][q]) nan += std::isnan(v);
    EXPECT_EQ(nan, 0u) << names[q];
    EXPECT_LE(normalised_error(out[0][q], out[1][q]), 1e-8) << names[q];
    double norm = 0;
    for (float v : out[1][q]) norm += double(v) * v;
    EXPECT_GT(norm, 0.0) << names[q];
  }
}

// The reference's backward against central differences of the forward's record fields in double: L = Σ w·record.
TEST(SplatProjectBackward, ReferenceMatchesCentralDifferences) {
  auto s = splat_scene(40, 11, splat_camera(120, 90, 110.0), 10.0);
  // A few with the clamp acting (mean far to the side).
  // A few with the clamp acting: means far to the side, large enough to reach into the image.
  for (uint32_t i = 0; i < 4; ++i) {
    s.means[3 * i] += (i % 2 ? 1 : -1) * 900.0;
    const double big[6] = {300.0 * 300, 2000, -1000, 250.0 * 250, 500, 280.0 * 280};
    for (int k = 0; k < 6; ++k) s.covs[6 * i + k] = big[k];
  }
  const SplatCamera cam = camera_op(s.camera);
  const std::vector<float> wf = random_vector(kSplatRecordFloats * s.n, 12);
  std::vector<double> w(wf.begin(), wf.end());
  for (uint32_t i = 0; i < s.n; ++i) w[kSplatRecordFloats * i + 9] = w[kSplatRecordFloats * i + 10] = w[kSplatRecordFloats * i + 11] = 0;
  auto loss = [&](const SplatScene& sc) {
    std::vector<double> proj(kSplatRecordFloats * sc.n);
    std::vector<uint32_t> rect(4 * sc.n), key(sc.n), count(sc.n);
    ref::splat_project<double>({sc.n, cam}, sc.means.data(), sc.covs.data(), sc.opacity.data(), sc.colour.data(), proj.data(),
                               rect.data(), key.data(), count.data());
    double l = 0;
    for (size_t k = 0; k < proj.size(); ++k) l += w[k] * proj[k];
    return l;
  };
  std::vector<double> proj(kSplatRecordFloats * s.n);
  std::vector<uint32_t> rect(4 * s.n), key(s.n), count(s.n);
  ref::splat_project<double>({s.n, cam}, s.means.data(), s.covs.data(), s.opacity.data(), s.colour.data(), proj.data(),
                             rect.data(), key.data(), count.data());
  for (uint32_t i = 0; i < s.n; ++i) ASSERT_GT(count[i], 0u) << i;
  // The clamp acts on the first four.
  for (uint32_t i = 0; i < 4; ++i) {
    const ref::SplatView v = ref::splat_view(cam, &s.means[3 * i], &s.covs[6 * i]);
    EXPECT_TRUE(v.clamp_x) << i;
  }
  std::vector<double> dm(3 * s.n), dc(6 * s.n), dop(s.n), dcol(3 * s.n);
  ref::splat_project_backward<double>({s.n, cam}, s.means.data(), s.covs.data(), count.data(), w.data(), dm.data(), dc.data(),
                                      dop.data(), dcol.data());
  auto check = [&](std::vector<double>& param, const std::vector<double>& grad, const char* name) {
    double worst = 0, scale = 0;
    for (double g : grad) scale = std::max(scale, std::abs(g));
    for (size_t k = 0; k < param.size(); ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(param[k])), keep = param[k];
      param[k] = keep + h;
      const double lp = loss(s);
      param[k] = keep - h;
      const double lm = loss(s);
      param[k] = keep;
      worst = std::max(worst, std::abs((lp - lm) / (2 * h) - grad[k]));
    }
    EXPECT_LE(worst, 1e-5 * scale) << name << " (largest gradient " << scale << ")";
    EXPECT_GT(scale, 0.0) << name;
  };
  check(s.means, dm, "means");
  check(s.covs, dc, "covs");
  check(s.opacity, dop, "opacity");
  check(s.colour, dcol, "colour");
}

// The Jacobian clamp is about the full image's extent: for a centred principal point it is 3DGS's ±1.3·tan(half fov),
// and a crop that carries its full image's clamp (PinholeCamera::clamp_x / _y) renders exactly the full frame's pixels
// in its box on both backends, where one clamped about its own width (the bug this replaced) does not.
TEST(SplatProject, ClampIsTheFullImagesExtent) {
  const SplatClampRange centred = splat_image_clamp(200, 180.0, 99.5);
  EXPECT_NEAR(centred.lo, -1.3 * 200 / (2 * 180.0), 1e-15);
  EXPECT_NEAR(centred.hi, 1.3 * 200 / (2 * 180.0), 1e-15);
  const SplatClampRange off = splat_image_clamp(200, 180.0, 39.5);  // edges −0.5 and 199.5 widened by 30 px
  EXPECT_NEAR(off.lo, -(39.5 + 0.5 + 30) / 180.0, 1e-15);
  EXPECT_NEAR(off.hi, (199.5 - 39.5 + 30) / 180.0, 1e-15);
  const splat::PinholeCamera full = splat::with_image_clamp(splat_camera(200, 150, 180.0));
  EXPECT_EQ(camera_op(full).clamp_range_x().lo, splat_image_clamp(200, full.fx, full.cx).lo);
  // A box near the right edge, off the optical axis: about its own width the clamp would act on all of it.
  const int x0 = 136, y0 = 44, bw = 64, bh = 60;
  splat::PinholeCamera crop = full;
  crop.width = bw, crop.height = bh, crop.cx -= x0, crop.cy -= y0;
  splat::PinholeCamera own = crop;
  own.clamp_x = own.clamp_y = {};
  // Long along the depth (σ_z 30 mm), where the clamped J's last column shapes the footprint most.
  auto s = splat_scene(600, 21, full, 2.0, 2.0, 12.0, 0.3, 0.95);
  for (uint32_t i = 0; i < s.n; ++i) s.covs[6 * i + 5] += 30.0 * 30.0;
  for (auto& be : both_backends()) {
    const auto g = upload(*be, s);
    const std::vector<float> a = be->read(splat::render(*be, full, g).image);
    const std::vector<float> b = be->read(splat::render(*be, crop, g).image);
    const std::vector<float> c = be->read(splat::render(*be, own, g).image);
    double worst = 0, worst_own = 0, rat = 0;
    for (int y = 0; y < bh; ++y)
      for (int x = 0; x < 3 * bw; ++x) {
        const float f = a[(size_t(y0 + y) * full.width + x0) * 3 + x];
        worst = std::max(worst, double(std::abs(b[size_t(y) * bw * 3 + x] - f)));
        worst_own = std::max(worst_own, double(std::abs(c[size_t(y) * bw * 3 + x] - f)));
        rat = std::max(rat, double(f));
      }
    EXPECT_GT(rat, 0.2) << be->name() << ": nothing in the box";
    EXPECT_LE(worst, 1e-5) << be->name() << ": the crop is not the full frame's box";  // 6.9e-7 vk, 3.6e-7 ref
    EXPECT_GT(worst_own, 0.01) << be->name() << ": the crop's own clamp should differ (the scene does not test it)";
  }
}

TEST(SplatProject, BadInputNamesTheOperand) {
  auto be = ref_backend();
  const auto s = splat_scene(10, 1, splat_camera(64, 48, 60.0));
  auto g = upload(*be, s);
  splat::PinholeCamera cam = s.camera;
  cam.width = 0;
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no std::invalid_argument");
  };
  EXPECT_NE(message([&] { splat::render(*be, cam, g); }).find("camera width"), std::string::npos);
  splat::GaussiansWorld bad = g;
  bad.covs = be->tensor(5);
  EXPECT_NE(message([&] { splat::render(*be, s.camera, bad); }).find("covs"), std::string::npos);
  bad = g;
  bad.n = 11;
  EXPECT_NE(message([&] { splat::render(*be, s.camera, bad); }).find("means"), std::string::npos);
  Tensor proj = be->tensor(kSplatRecordFloats * 10), rect = be->tensor(40), key = be->tensor(10), count = be->tensor(9);
  EXPECT_NE(message([&] { be->splat_project({10, camera_op(s.camera)}, g.means, g.covs, g.opacity, g.colour, proj, rect, key, count); })
                .find("count"),
            std::string::npos);
  Tensor big = be->tensor(kSplatRecordFloats * 10 + 4);
  Tensor misaligned = big.slice(1, kSplatRecordFloats * 10);
  count = be->tensor(10);
  EXPECT_NE(message([&] { be->splat_project({10, camera_op(s.camera)}, g.means, g.covs, g.opacity, g.colour, misaligned, rect, key, count); })
                .find("proj must start at a multiple of 4"),
            std::string::npos);
  SplatCamera c = camera_op(s.camera);
  c.fx = 0;
  count = be->tensor(10);
  EXPECT_NE(message([&] { be->splat_project({10, c}, g.means, g.covs, g.opacity, g.colour, proj, rect, key, count); }).find("camera fx"),
            std::string::npos);
  auto vk = vk_backend();
  auto gv = upload(*vk, s);
  EXPECT_NE(message([&] { splat::render(*vk, s.camera, g); }).find("another backend"), std::string::npos);
  const Tensor img = vk->tensor(3 * 64 * 48), small = vk->tensor(3 * 64 * 47);
  EXPECT_NE(message([&] { splat::ssim_loss(*vk, 64, 48, img, small); }).find("target"), std::string::npos);
  EXPECT_NE(message([&] { splat::ssim_loss(*vk, 0, 48, img, img); }).find("width"), std::string::npos);
}

}  // namespace
