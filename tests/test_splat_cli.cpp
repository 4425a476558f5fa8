// The GaussianRat commands end to end on a tiny simulated dataset with images: splat train (and --resume), splat eval
// (report files), splat export (.ply), render (PNG, EXR, orbit, strip, MP4, --width/--height, --crop-margin); and the
// bad inputs that must exit 2 naming the file or option with nothing written: an unknown camera (train, eval,
// render), a frame range without frames, an image of the wrong size (train, eval), missing images (train, and eval
// partway through its views), a Gaussians file of another surface (eval, render), a baseline file given as GaussianRat.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "ratbody/data/dataset.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/ply.hpp"
#include "support/run_cli.hpp"

namespace {
namespace fs = std::filesystem;
using ratbody::test::run_cli;

struct Env {
  std::string dir, data, model;
};

const Env& env() {
  static Env e = [] {
    Env x;
    x.dir = (fs::temp_directory_path() / ("ratbody_splat_cli_" + std::to_string(::getpid()))).string();
    fs::create_directories(x.dir);
    x.data = x.dir + "/data";
    x.model = x.dir + "/model.safetensors";
    auto s = run_cli("simulate --out " + x.data + " --frames 24 --images");
    EXPECT_EQ(s.code, 0) << s.out;
    auto t = run_cli("train --data " + x.data + " --split D1-a --out " + x.model +
                     " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 2");
    EXPECT_EQ(t.code, 0) << t.out;
    return x;
  }();
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  };
  static const Cleanup cleanup{e.dir};
  return e;
}

std::string common(const Env& e) { return " --backend ref --data " + e.data + " --model " + e.model + " --session s07w"; }

TEST(SplatCli, TrainEvalExportRender) {
  const Env& e = env();
  const std::string g = e.dir + "/g.safetensors", b = e.dir + "/b.safetensors";
  auto t = run_cli("splat train" + common(e) + " --frames 0:3 --train-cameras 0,2,4 --iterations 20 --out " + g);
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("20/20"), std::string::npos) << t.out;
  // Resuming a finished run to a longer one continues from its iteration.
  auto r = run_cli("splat train" + common(e) + " --frames 0:3 --train-cameras 0,2,4 --iterations 30 --resume --out " + g);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("resumed " + g + " at iteration 20"), std::string::npos) << r.out;
  auto tb = run_cli("splat train" + common(e) + " --frames 0:0 --train-cameras 0,2,4 --iterations 20 --baseline --out " + b);
  ASSERT_EQ(tb.code, 0) << tb.out;
  const std::string rep = e.dir + "/report";
  auto ev = run_cli("splat eval" + common(e) + " --frames 10:11 --cameras 1,3 --gaussians " + g + " --baseline " + b +
                    " --report " + rep + " --pictures 1");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_TRUE(fs::exists(rep + "/report.md"));
  EXPECT_TRUE(fs::exists(rep + "/report.json"));
  std::ifstream md(rep + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("| GaussianRat |"), std::string::npos) << text;
  EXPECT_NE(text.find("| one-scene 3DGS |"), std::string::npos) << text;
  EXPECT_NE(text.find("| 11 |"), std::string::npos) << "no per-frame row for frame 11: " << text;
  int pictures = 0;
  for (const auto& f : fs::directory_iterator(rep)) pictures += f.path().extension() == ".png";
  EXPECT_EQ(pictures, 1);
  const std::string ply = e.dir + "/frame5.ply";
  auto ex = run_cli("splat export" + common(e) + " --frame 5 --gaussians " + g + " --out " + ply);
  ASSERT_EQ(ex.code, 0) << ex.out;
  EXPECT_GT(ratbody::splat::read_gaussians_ply(ply).size(), 0);
  const std::string out = e.dir + "/render";
  auto rd = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                    " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera cam01 --orbit 2 --frames 0:1 --exr --strip --out " + out);
  ASSERT_EQ(rd.code, 0) << rd.out;
  EXPECT_TRUE(fs::exists(out + "/orbit/000000_1.png")) << rd.out;
  EXPECT_TRUE(fs::exists(out + "/orbit/000001_1.exr")) << rd.out;
  EXPECT_TRUE(fs::exists(out + "/orbit/000001_1_depth.exr")) << rd.out;
  EXPECT_TRUE(fs::exists(out + "/orbit/sequence_1.png")) << rd.out;
  EXPECT_FALSE(fs::exists(out + "/orbit/000002_0.png")) << "--frames 0:1 rendered frame 2";
  // One camera's frames as an MP4 beside its PNGs (the video's own read-back is test_splat_video's).
  const std::string mp4 = e.dir + "/cam01.mp4";
  auto rv = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                    " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera cam01 --frames 0:2 --video " +
                    mp4 + " --fps 10 --out " + out + "_video");
  ASSERT_EQ(rv.code, 0) << rv.out;
  EXPECT_GT(fs::file_size(mp4), 100u) << rv.out;
  EXPECT_NE(rv.out.find("3 frames at 10 fps"), std::string::npos) << rv.out;
  EXPECT_TRUE(fs::exists(out + "_video/cam01/000002.png")) << rv.out;
  // --width/--height: the same view at half the calibrated 160×120, about the 2×2 mean of the full frame's pixels.
  auto rh = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                    " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera cam01 --frames 0:0 --width 80 --height 60 --out " +
                    out + "_half");
  ASSERT_EQ(rh.code, 0) << rh.out;
  {
    const ratbody::splat::Image half = ratbody::splat::read_image(out + "_half/cam01/000000.png");
    const ratbody::splat::Image whole = ratbody::splat::read_image(out + "_video/cam01/000000.png");
    ASSERT_EQ(half.width, 80);
    ASSERT_EQ(half.height, 60);
    ASSERT_EQ(whole.width, 160);
    double diff = 0, spread = 0;
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 80; ++x)
        for (int c = 0; c < 3; ++c) {
          double m = 0;
          for (int k = 0; k < 4; ++k) m += whole.rgb[(size_t(2 * y + k / 2) * 160 + 2 * x + k % 2) * 3 + c] / 4;
          diff += std::abs(half.rgb[(size_t(y) * 80 + x) * 3 + c] - m);
          spread += std::abs(m - whole.rgb[c]);
        }
    std::printf("render --width 80 --height 60: mean |half - 2x2 mean of full| %.4f, full's mean |pixel - corner| %.4f\n",
                diff / (80 * 60 * 3), spread / (80 * 60 * 3));
    // Measured 0.0040 against 0.0092: the rat's edges differ (the 0.3 px low-pass is wider at half size); a frame of
    // background alone, or the rat in another place, is at least the second figure away.
    EXPECT_GT(spread / (80 * 60 * 3), 0.005) << "the view shows nothing but the background";
    EXPECT_LT(diff, 0.6 * spread) << "the half-size render is not the full view at half size";
  }
  // --crop-margin: every frame of the camera cut to one box around the rat (even sides, inside the 160×120 view),
  // the strip the three frames of --every 2 side by side, each the full frame's pixels in the box it names: the crop
  // keeps the full image's Jacobian clamp (PinholeCamera::clamp_x / _y), so it projects every Gaussian as the full
  // frame does and only the PNGs' 8-bit rounding of float values that differ in their last bits can part them.
  auto rc = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                    " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera cam01 --frames 0:4 --every 2 --strip --crop-margin 3 --out " +
                    out + "_crop");
  ASSERT_EQ(rc.code, 0) << rc.out;
  EXPECT_TRUE(fs::exists(out + "_crop/cam01/000004.png")) << rc.out;  // --every 2: frames 0, 2, 4
  EXPECT_FALSE(fs::exists(out + "_crop/cam01/000001.png")) << rc.out;
  int cw = 0, ch = 0, x0 = -1, y0 = -1;
  ASSERT_EQ(std::sscanf(rc.out.c_str() + rc.out.find("cam01 cut to"), "cam01 cut to %dx%d at (%d, %d)", &cw, &ch, &x0, &y0), 4) << rc.out;
  const ratbody::splat::Image f0 = ratbody::splat::read_image(out + "_crop/cam01/000000.png");
  const ratbody::splat::Image strip = ratbody::splat::read_image(out + "_crop/cam01/strip.png");
  EXPECT_EQ(f0.width, cw);
  EXPECT_EQ(f0.height, ch);
  EXPECT_LT(f0.width, 160);
  EXPECT_LT(f0.height, 120);
  EXPECT_GT(f0.width, 8);
  EXPECT_EQ(f0.width % 2, 0);
  EXPECT_EQ(f0.height % 2, 0);
  EXPECT_EQ(strip.width, 3 * f0.width);
  EXPECT_EQ(strip.height, f0.height);
  const ratbody::splat::Image full = ratbody::splat::read_image(out + "_video/cam01/000000.png");
  ASSERT_TRUE(x0 >= 0 && y0 >= 0 && x0 + cw <= full.width && y0 + ch <= full.height) << rc.out;
  double worst = 0, rat = 0;
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw * 3; ++x) {
      const float a = f0.rgb[size_t(y) * cw * 3 + x], b = full.rgb[(size_t(y0 + y) * full.width + x0) * 3 + x];
      worst = std::max(worst, double(std::abs(a - b)));
      rat = std::max(rat, double(std::abs(b - full.rgb[x % 3])));  // something in the box differs from the corner
    }
  // Measured: 0 (the PNGs' bytes in the box are the same); one 8-bit step allowed for a rounding flip.
  EXPECT_LE(worst, 1.0 / 255 + 1e-6) << "the crop is not the full frame's box: " << worst * 255 << "/255";
  EXPECT_GT(rat, 0.1) << "the box holds no rat";
  auto bad = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                     " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera cam01 --orbit 2 --crop-margin 3 --out " +
                     out + "_crop2");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--crop-margin"), std::string::npos) << bad.out;
}

// --sh-degree 1: the Gaussians file carries sh1, the export writes f_rest, eval renders it; a degree other than 0
// or 1, and --resume on a file of the other degree, exit 2 naming the option.
TEST(SplatCli, ShDegreeOneTrainsEvaluatesAndExports) {
  const Env& e = env();
  const std::string g = e.dir + "/sh.safetensors";
  auto t = run_cli("splat train" + common(e) + " --frames 0:1 --train-cameras 0,2 --iterations 10 --sh-degree 1 --out " + g);
  ASSERT_EQ(t.code, 0) << t.out;
  const auto f = ratbody::io::read_safetensors(g);
  EXPECT_EQ(f.metadata.at("sh_degree"), "1");
  ASSERT_TRUE(f.tensors.count("sh1"));
  EXPECT_EQ(f.tensors.at("sh1").shape[1], 9u);
  const std::string ply = e.dir + "/sh.ply";
  auto ex = run_cli("splat export" + common(e) + " --frame 5 --gaussians " + g + " --out " + ply);
  ASSERT_EQ(ex.code, 0) << ex.out;
  const auto p = ratbody::splat::read_gaussians_ply(ply);
  EXPECT_EQ(p.sh1.cols(), 9);
  EXPECT_EQ(p.sh1.rows(), p.size());
  auto ev = run_cli("splat eval" + common(e) + " --frames 10:10 --cameras 1 --gaussians " + g + " --report " + e.dir + "/sh_report");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_TRUE(fs::exists(e.dir + "/sh_report/report.json"));
  auto two = run_cli("splat train" + common(e) + " --frames 0:1 --train-cameras 0 --iterations 2 --sh-degree 2 --out " + e.dir + "/sh2.safetensors");
  EXPECT_EQ(two.code, 2) << two.out;
  EXPECT_NE(two.out.find("--sh-degree"), std::string::npos) << two.out;
  EXPECT_FALSE(fs::exists(e.dir + "/sh2.safetensors"));
  auto mix = run_cli("splat train" + common(e) + " --frames 0:1 --train-cameras 0,2 --iterations 12 --resume --out " + g);
  EXPECT_EQ(mix.code, 2) << mix.out;
  EXPECT_NE(mix.out.find("--sh-degree"), std::string::npos) << mix.out;
}

TEST(SplatCli, BadInputExitsTwoNamingTheFileOrOption) {
  const Env& e = env();
  auto cam = run_cli("splat train" + common(e) + " --frames 0:3 --train-cameras cam99 --iterations 2 --out " + e.dir + "/x.safetensors");
  EXPECT_EQ(cam.code, 2) << cam.out;
  EXPECT_NE(cam.out.find("cam99"), std::string::npos) << cam.out;
  auto range = run_cli("splat train" + common(e) + " --frames 500:600 --iterations 2 --out " + e.dir + "/x.safetensors");
  EXPECT_EQ(range.code, 2) << range.out;
  EXPECT_NE(range.out.find("--frames"), std::string::npos) << range.out;
  EXPECT_FALSE(fs::exists(e.dir + "/x.safetensors"));
  // An image of the wrong size, in a copy of the dataset.
  const std::string copy = e.dir + "/data_bad";
  fs::copy(e.data, copy, fs::copy_options::recursive);
  const std::string img = ratbody::data::frame_image_path(copy, "images", "s07w", "cam00", 2);
  ratbody::splat::write_png(img, ratbody::splat::Image{10, 10, std::vector<float>(300, 0.5f)});
  auto size = run_cli("splat train --backend ref --data " + copy + " --model " + e.model +
                      " --session s07w --frames 0:3 --train-cameras 0 --iterations 2 --out " + e.dir + "/x.safetensors");
  EXPECT_EQ(size.code, 2) << size.out;
  EXPECT_NE(size.out.find(img), std::string::npos) << size.out;
  EXPECT_FALSE(fs::exists(e.dir + "/x.safetensors"));
  // Missing images: the first missing one is named.
  fs::remove_all(copy + "/images/s07w/cam02");
  auto none = run_cli("splat train --backend ref --data " + copy + " --model " + e.model +
                      " --session s07w --frames 0:3 --train-cameras 2 --iterations 2 --out " + e.dir + "/x.safetensors");
  EXPECT_EQ(none.code, 2) << none.out;
  EXPECT_NE(none.out.find("no image"), std::string::npos) << none.out;
  EXPECT_NE(none.out.find(ratbody::data::frame_image_path(copy, "images", "s07w", "cam02", 0)), std::string::npos) << none.out;
  EXPECT_FALSE(fs::exists(e.dir + "/x.safetensors"));
  // A Gaussians file of another surface (its face hash changed), and a baseline given as GaussianRat.
  const std::string g = e.dir + "/g2.safetensors", b = e.dir + "/b2.safetensors";
  ASSERT_EQ(run_cli("splat train" + common(e) + " --frames 0:1 --train-cameras 0 --iterations 2 --out " + g).code, 0);
  ASSERT_EQ(run_cli("splat train" + common(e) + " --frames 0:0 --train-cameras 0 --iterations 2 --baseline --out " + b).code, 0);
  auto f = ratbody::io::read_safetensors(g);
  f.metadata["mesh.hash"] = "12345";
  const std::string other = e.dir + "/other.safetensors";
  ratbody::io::write_safetensors(other, f);
  auto mis = run_cli("splat eval" + common(e) + " --frames 10:10 --cameras 1 --gaussians " + other + " --report " + e.dir + "/r2");
  EXPECT_EQ(mis.code, 2) << mis.out;
  EXPECT_NE(mis.out.find(other), std::string::npos) << mis.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r2"));
  auto kind = run_cli("splat eval" + common(e) + " --frames 10:10 --cameras 1 --gaussians " + b + " --report " + e.dir + "/r3");
  EXPECT_EQ(kind.code, 2) << kind.out;
  EXPECT_NE(kind.out.find("--gaussians"), std::string::npos) << kind.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r3"));
  auto ecam = run_cli("splat eval" + common(e) + " --frames 10:10 --cameras 1,cam99 --gaussians " + g + " --report " + e.dir + "/r6");
  EXPECT_EQ(ecam.code, 2) << ecam.out;
  EXPECT_NE(ecam.out.find("cam99"), std::string::npos) << ecam.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r6"));
  // A held-out range whose second camera has no images: cam01's view renders first, then cam02's image is missing.
  // Nothing is written under --report (its pictures of the views before used to be).
  auto gap = run_cli("splat eval --backend ref --data " + copy + " --model " + e.model + " --session s07w --frames 10:11 --cameras 1,2 --gaussians " +
                     g + " --report " + e.dir + "/r7");
  EXPECT_EQ(gap.code, 2) << gap.out;
  EXPECT_NE(gap.out.find(ratbody::data::frame_image_path(copy, "images", "s07w", "cam02", 10)), std::string::npos) << gap.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r7"));
  // An image of the wrong size met by eval after a good view (cam01 of frame 2, then the 10×10 cam00 of frame 2).
  auto esize = run_cli("splat eval --backend ref --data " + copy + " --model " + e.model + " --session s07w --frames 2:2 --cameras 1,0 --gaussians " +
                       g + " --report " + e.dir + "/r9");
  EXPECT_EQ(esize.code, 2) << esize.out;
  EXPECT_NE(esize.out.find(img), std::string::npos) << esize.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r9"));
  auto rmis = run_cli("render --backend ref --gaussians " + other + " --model " + e.model + " --keypoints " + e.data +
                      " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera cam00 --out " + e.dir + "/r8");
  EXPECT_EQ(rmis.code, 2) << rmis.out;
  EXPECT_NE(rmis.out.find(other), std::string::npos) << rmis.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r8"));
  auto rcam = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                      " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera nope --out " + e.dir + "/r4");
  EXPECT_EQ(rcam.code, 2) << rcam.out;
  EXPECT_NE(rcam.out.find("nope"), std::string::npos) << rcam.out;
  EXPECT_FALSE(fs::exists(e.dir + "/r4"));
  auto rvid = run_cli("render --backend ref --gaussians " + g + " --model " + e.model + " --keypoints " + e.data +
                      " --session s07w --individual rat_7w --calibration " + e.data + "/calibration.toml --camera all --video " +
                      e.dir + "/all.mp4 --out " + e.dir + "/r5");
  EXPECT_EQ(rvid.code, 2) << rvid.out;
  EXPECT_NE(rvid.out.find("--video"), std::string::npos) << rvid.out;
  EXPECT_FALSE(fs::exists(e.dir + "/all.mp4"));
}

}  // namespace
