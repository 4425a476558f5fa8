// Training GaussianRat and the one-scene baseline (splat/train.hpp) on the ref backend: the loss falls on a small
// scene whose targets are rendered from known Gaussians; densification keeps a Gaussian on every face; a checkpoint
// resumed gives the bytes of an uninterrupted run; files that do not match the surface are refused.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <unistd.h>

#include "ratbody/backend.hpp"
#include "ratbody/error.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/train.hpp"
#include "test_splat_grid.hpp"
#include <opencv2/imgcodecs.hpp>
#include <cstdlib>

namespace ratbody::splat {
namespace {
namespace fs = std::filesystem;

struct Scene {
  Eigen::MatrixXi F;
  std::vector<SplatFrame> frames;
  std::vector<SplatView> views;
  BoundGaussians truth, start;
};

// The grid of test_splat_grid.hpp in its two poses; targets rendered from its coloured "true" Gaussians.
Scene scene(Backend& be) {
  Scene s;
  const test::GridMesh grid = test::grid_mesh();
  s.F = grid.F;
  s.frames = {{grid.V, Eigen::VectorXd::Zero(2)}, {grid.V_bent, Eigen::VectorXd::Constant(2, 0.5)}};
  s.truth = test::grid_truth(s.F);
  BindingInit si;
  si.per_face = 1, si.seed = 11;
  s.start = init_binding(static_cast<int>(s.F.rows()), 2, si);
  const std::vector<Eigen::Vector3d> eyes = {{0, -60, 90}, {60, 0, 90}, {-50, 40, 80}, {10, 60, 100}};
  for (int fr = 0; fr < 2; ++fr)
    for (size_t c = 0; c < eyes.size(); ++c) {
      SplatView v;
      v.frame = fr;
      v.camera = test::look_at_origin(eyes[c], 48, 40, 45);
      v.image = render_image(be, v.camera, bind(s.frames[fr].vertices, s.F, s.truth, s.frames[fr].pose));
      v.name = "frame" + std::to_string(fr) + "/cam" + std::to_string(c);
      s.views.push_back(std::move(v));
    }
  return s;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("ratbody_splat_train_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

double mean_loss(Backend& be, const SplatTrainer& t, const Scene& s) {
  double sum = 0;
  for (const auto& v : s.views) {
    const auto img = render_image(be, v.camera, t.world(s.frames[v.frame]));
    sum += psnr(img, v.image, int(v.camera.width), int(v.camera.height));
  }
  return sum / s.views.size();
}

TEST(SplatTrain, GaussianRatLearnsTheSceneAndKeepsEveryFace) {
  auto be = make_backend("ref");
  const Scene s = scene(*be);
  SplatTrainOptions o;
  o.iterations = 160;
  o.densify.from = 40, o.densify.until = 120, o.densify.every = 40, o.densify.grow_fraction = 0.2;
  SplatTrainer t(*be, s.F, static_cast<int>(s.frames[0].vertices.rows()), s.start, o);
  const double before = mean_loss(*be, t, s);
  int densified = 0;
  for (int i = 0; i < o.iterations; ++i) densified += t.step(s.frames, s.views).densified;
  const double after = mean_loss(*be, t, s);
  RecordProperty("psnr_before", std::to_string(before));
  RecordProperty("psnr_after", std::to_string(after));
  EXPECT_GT(after, before + 6) << "mean PSNR over the 8 views: " << before << " dB before, " << after << " after";
  EXPECT_EQ(densified, 2);
  EXPECT_GT(t.size(), s.start.size());
  const SplatModel m = t.model();
  std::vector<int> per_face(s.F.rows(), 0);
  for (int i = 0; i < m.gaussians.size(); ++i) ++per_face[m.gaussians.face[i]];
  for (int k : per_face) EXPECT_GE(k, 1);
}

TEST(SplatTrain, OneSceneBaselineLearnsItsFrame) {
  auto be = make_backend("ref");
  Scene s = scene(*be);
  std::vector<SplatView> frame0;
  for (const auto& v : s.views)
    if (v.frame == 0) frame0.push_back(v);
  SplatTrainOptions o;
  o.iterations = 120;
  o.densify.from = 40, o.densify.until = 100, o.densify.every = 40;
  SplatTrainer t(*be, free_from_binding(s.frames[0].vertices, s.F, s.start, s.frames[0].pose), o);
  EXPECT_FALSE(t.bound());
  s.views = frame0;
  const double before = mean_loss(*be, t, s);
  for (int i = 0; i < o.iterations; ++i) t.step({}, frame0);
  const double after = mean_loss(*be, t, s);
  EXPECT_GT(after, before + 6) << before << " dB before, " << after << " after";
}

TEST(SplatTrain, ResumeGivesTheBytesOfAnUninterruptedRun) {
  auto be = make_backend("ref");
  const Scene s = scene(*be);
  SplatTrainOptions o;
  o.iterations = 24;
  o.densify.from = 8, o.densify.until = 20, o.densify.every = 8;  // rounds at 8 and 16: one on each side of the cut
  const fs::path dir = scratch();
  const int nv = static_cast<int>(s.frames[0].vertices.rows());
  {
    SplatTrainer t(*be, s.F, nv, s.start, o);
    for (int i = 0; i < o.iterations; ++i) t.step(s.frames, s.views);
    t.save((dir / "straight.safetensors").string());
  }
  {
    SplatTrainer t(*be, s.F, nv, s.start, o);
    for (int i = 0; i < 11; ++i) t.step(s.frames, s.views);
    t.save((dir / "half.safetensors").string());
  }
  {
    SplatTrainer t = SplatTrainer::resume(*be, (dir / "half.safetensors").string(), s.F, o);
    EXPECT_EQ(t.iteration(), 11);
    while (t.iteration() < o.iterations) t.step(s.frames, s.views);
    t.save((dir / "resumed.safetensors").string());
  }
  const std::string a = bytes_of((dir / "straight.safetensors").string()), b = bytes_of((dir / "resumed.safetensors").string());
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "resumed run differs from the uninterrupted one";
  // The model in the file is the trainer's.
  const SplatModel m = load_splat_model((dir / "straight.safetensors").string());
  EXPECT_TRUE(m.bound);
  EXPECT_EQ(m.iteration, 24);
  EXPECT_EQ(m.mesh_faces, s.F.rows());
  // Another surface is refused, naming the file.
  Eigen::MatrixXi F2 = s.F;
  std::swap(F2(0, 0), F2(0, 1));
  try {
    SplatTrainer::resume(*be, (dir / "half.safetensors").string(), F2, o);
    ADD_FAILURE() << "resume on another surface did not throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("half.safetensors"), std::string::npos) << e.what();
  }
  EXPECT_THROW(m.world(F2, s.frames[0]), InputError);
  fs::remove_all(dir);
}

// Degree-1 SH colour (BindingInit::sh_degree 1): the coefficients start at 0 and move, the loss falls, the file
// holds sh1 and says sh_degree 1, and 11 + 13 iterations with a save between give the bytes of 24 straight; the
// free baseline trains with sh1 too.
TEST(SplatTrain, ShDegreeOneTrainsAndResumesExactly) {
  auto be = make_backend("ref");
  const Scene s = scene(*be);
  SplatTrainOptions o;
  o.iterations = 24;
  o.densify.from = 8, o.densify.until = 20, o.densify.every = 8;
  BindingInit si;
  si.per_face = 1, si.seed = 11, si.sh_degree = 1;
  const BoundGaussians start = init_binding(static_cast<int>(s.F.rows()), 2, si);
  ASSERT_EQ(start.sh1.cols(), 9);
  EXPECT_EQ(start.sh1.cwiseAbs().maxCoeff(), 0.0);
  const fs::path dir = scratch();
  const int nv = static_cast<int>(s.frames[0].vertices.rows());
  double before = 0, after = 0;
  {
    SplatTrainer t(*be, s.F, nv, start, o);
    EXPECT_EQ(t.sh_degree(), 1);
    before = mean_loss(*be, t, s);
    for (int i = 0; i < o.iterations; ++i) t.step(s.frames, s.views);
    after = mean_loss(*be, t, s);
    t.save((dir / "straight.safetensors").string());
  }
  EXPECT_GT(after, before + 1.0) << "PSNR did not rise";
  {
    SplatTrainer t(*be, s.F, nv, start, o);
    for (int i = 0; i < 11; ++i) t.step(s.frames, s.views);
    t.save((dir / "half.safetensors").string());
  }
  {
    SplatTrainer t = SplatTrainer::resume(*be, (dir / "half.safetensors").string(), s.F, o);
    EXPECT_EQ(t.sh_degree(), 1);
    while (t.iteration() < o.iterations) t.step(s.frames, s.views);
    t.save((dir / "resumed.safetensors").string());
  }
  const std::string a = bytes_of((dir / "straight.safetensors").string()), b = bytes_of((dir / "resumed.safetensors").string());
  EXPECT_TRUE(a == b) << "resumed run differs from the uninterrupted one";
  EXPECT_NE(a.find("\"sh_degree\":\"1\""), std::string::npos);
  const SplatModel m = load_splat_model((dir / "straight.safetensors").string());
  ASSERT_EQ(m.gaussians.sh1.cols(), 9);
  ASSERT_EQ(m.gaussians.sh1.rows(), m.gaussians.size());
  EXPECT_GT(m.gaussians.sh1.cwiseAbs().maxCoeff(), 1e-4) << "the SH coefficients never moved";
  EXPECT_EQ(m.world(s.F, s.frames[0]).sh1.rows(), m.gaussians.size());
  // An RGB file has no sh1 and says degree 0.
  {
    SplatTrainer t(*be, s.F, nv, s.start, o);
    EXPECT_EQ(t.sh_degree(), 0);
    t.step(s.frames, s.views);
    t.save((dir / "rgb.safetensors").string());
    EXPECT_EQ(load_splat_model((dir / "rgb.safetensors").string()).gaussians.sh1.size(), 0);
    EXPECT_NE(bytes_of((dir / "rgb.safetensors").string()).find("\"sh_degree\":\"0\""), std::string::npos);
  }
  // The free baseline with sh1.
  {
    FreeGaussians fg = free_from_binding(s.frames[0].vertices, s.F, start, s.frames[0].pose);
    ASSERT_EQ(fg.sh1.cols(), 9);
    SplatTrainOptions fo = o;
    fo.iterations = 6;
    SplatTrainer t(*be, fg, fo);
    EXPECT_EQ(t.sh_degree(), 1);
    for (int i = 0; i < fo.iterations; ++i) t.step(s.frames, s.views);
    EXPECT_GT(t.model().free.sh1.cwiseAbs().maxCoeff(), 1e-5);
  }
  fs::remove_all(dir);
}

TEST(SplatTrain, OpacityResetLowersEveryOpacityAndResumesExactly) {
  auto be = make_backend("ref");
  const Scene s = scene(*be);
  SplatTrainOptions o;
  o.iterations = 24;
  o.densify.from = 8, o.densify.until = 20, o.densify.every = 8;
  o.densify.opacity_reset_every = 12;  // one reset, at 12 (24 is past `until`)
  const double ceiling = std::log(0.01 / 0.99);
  const fs::path dir = scratch();
  const int nv = static_cast<int>(s.frames[0].vertices.rows());
  {
    SplatTrainer t(*be, s.F, nv, s.start, o);
    int resets = 0;
    for (int i = 0; i < o.iterations; ++i) {
      const SplatStep st = t.step(s.frames, s.views);
      resets += st.opacity_reset;
      if (st.iteration == 11) EXPECT_GT(t.model().gaussians.opacity.maxCoeff(), ceiling + 0.5);  // learnt: above 0.01
      if (st.iteration == 12) {
        EXPECT_TRUE(st.opacity_reset);
        EXPECT_LE(t.model().gaussians.opacity.maxCoeff(), ceiling + 1e-6);
      }
    }
    EXPECT_EQ(resets, 1);
    t.save((dir / "straight.safetensors").string());
  }
  {
    SplatTrainer t(*be, s.F, nv, s.start, o);
    for (int i = 0; i < 11; ++i) t.step(s.frames, s.views);
    t.save((dir / "half.safetensors").string());
    SplatTrainer r = SplatTrainer::resume(*be, (dir / "half.safetensors").string(), s.F, o);
    while (r.iteration() < o.iterations) r.step(s.frames, s.views);
    r.save((dir / "resumed.safetensors").string());
  }
  EXPECT_TRUE(bytes_of((dir / "straight.safetensors").string()) == bytes_of((dir / "resumed.safetensors").string()))
      << "resumed across the reset differs from the uninterrupted run";
  SplatTrainOptions bad = o;
  bad.densify.opacity_reset_value = 1.5;
  EXPECT_THROW(SplatTrainer(*be, s.F, nv, s.start, bad), InputError);
  fs::remove_all(dir);
}

TEST(SplatTrain, MetricsOnABox) {
  std::vector<float> a(4 * 3 * 3, 0.5f), b = a;
  b[0] = 0.6f;  // pixel (0, 0), red
  EXPECT_NEAR(psnr(a, b, 4, 3), 10 * std::log10(36 / 0.01), 1e-4);
  EXPECT_GT(psnr(a, b, 4, 3, {1, 0, 4, 3}), 99);
  std::vector<float> mask(12, 0.0f);
  mask[1 * 4 + 2] = 1;
  const Box box = mask_box(mask, 4, 3, 1);
  EXPECT_EQ(box.x0, 1);
  EXPECT_EQ(box.y0, 0);
  EXPECT_EQ(box.x1, 4);
  EXPECT_EQ(box.y1, 3);
  EXPECT_TRUE(mask_box(std::vector<float>(12, 0.0f), 4, 3, 1).empty());
}

TEST(SplatTrain, RenderViewGivesAlphaAndDepth) {
  auto be = make_backend("ref");
  // A wall of opaque Gaussians 120 mm in front of a camera looking along +z.
  PinholeCamera c;
  c.width = 40, c.height = 32, c.fx = c.fy = 40, c.cx = 19.5, c.cy = 15.5;
  c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.t = {0, 0, 0};
  WorldGaussians w;
  const int n = 15 * 15;
  w.means.resize(n, 3), w.covs.resize(n, 6), w.opacity.resize(n), w.colour.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    w.means.row(i) << 10.0 * (i % 15 - 7), 10.0 * (i / 15 - 7), 120;
    w.covs.row(i) << 36, 0, 0, 36, 0, 1;
    w.opacity[i] = 0.95;
    w.colour.row(i) << 0.8, 0.4, 0.2;
  }
  const RenderedView v = render_view(*be, c, w, {});
  ASSERT_EQ(v.alpha.size(), 40u * 32u);
  EXPECT_EQ(v.rgb, render_image(*be, c, w, {}));
  int covered = 0;
  for (size_t p = 0; p < v.alpha.size(); ++p) {
    EXPECT_GE(v.alpha[p], 0.0f);
    EXPECT_LE(v.alpha[p], 1.0f);
    if (v.alpha[p] > 0.5f) {
      ++covered;
      EXPECT_NEAR(v.depth[p], 120.0f, 0.05f) << p;
    }
  }
  EXPECT_GT(covered, 1000);
  // With degree-1 SH colour the colours change with the view and the depth does not (its pass carries z as colour).
  {
    WorldGaussians ws = w;
    ws.sh1 = Eigen::MatrixXd::Constant(n, 9, 0.3);
    const RenderedView vs = render_view(*be, c, ws, {});
    EXPECT_EQ(vs.depth, v.depth);
    EXPECT_EQ(vs.alpha, v.alpha);
    EXPECT_NE(vs.rgb, v.rgb);
  }
  // OpenEXR round trip (RGBA and depth).
  const fs::path dir = scratch();
  const std::string rgba = (dir / "v.exr").string(), depth = (dir / "v_depth.exr").string();
  write_exr_rgba(rgba, Image{40, 32, v.rgb}, v.alpha);
  write_exr_map(depth, 40, 32, v.depth);
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 1);  // OpenCV reads EXR only when asked to
  const cv::Mat a = cv::imread(rgba, cv::IMREAD_UNCHANGED), d = cv::imread(depth, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(a.type(), CV_32FC4);
  ASSERT_EQ(d.type(), CV_32FC1);
  const cv::Vec4f px = a.at<cv::Vec4f>(16, 20);
  EXPECT_EQ(px[2], v.rgb[(16 * 40 + 20) * 3]);  // OpenCV's BGRA: R third
  EXPECT_EQ(px[3], v.alpha[16 * 40 + 20]);
  EXPECT_EQ(d.at<float>(16, 20), v.depth[16 * 40 + 20]);
  fs::remove_all(dir);
}

// The whole chain (binding, render, loss and their backwards on ref) against central differences of the loss
// along the gradient, one parameter field at a time; and the rasteriser alone in world space.
TEST(SplatTrain, ChainedGradientMatchesDirectionalDifferences) {
  auto be = make_backend("ref");
  Scene s = scene(*be);
  const SplatView& view = s.views[1];
  BoundGaussians g = s.truth;
  for (int i = 0; i < g.size(); ++i) g.opacity[i] = 0.3, g.colour.row(i) *= 0.8;  // away from the target, α well above 1/255
  const Tensor target = be->tensor(view.image);
  auto to_vec = [](const Eigen::MatrixXd& m) {
    std::vector<float> v(size_t(m.rows()) * m.cols());
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      for (Eigen::Index c = 0; c < m.cols(); ++c) v[size_t(i) * m.cols() + c] = float(m(i, c));
    return v;
  };
  auto upload = [&](const WorldGaussians& w) {
    return GaussiansWorld{uint32_t(w.size()), be->tensor(to_vec(w.means)), be->tensor(to_vec(w.covs)),
                          be->tensor(to_vec(w.opacity)), be->tensor(to_vec(w.colour))};
  };
  Eigen::MatrixXd V = s.frames[0].vertices;
  const Eigen::VectorXd pose = s.frames[0].pose;
  auto loss = [&](const BoundGaussians& gg, const Eigen::MatrixXd& VV) {
    const GaussiansWorld gw = upload(bind(VV, s.F, gg, pose));
    const RenderOutput out = render(*be, view.camera, gw, {});
    return ssim_loss(*be, view.camera.width, view.camera.height, out.image, target).value;
  };
  const GaussiansWorld gw = upload(bind(V, s.F, g, pose));
  const RenderOutput out = render(*be, view.camera, gw, {});
  const SsimLoss L = ssim_loss(*be, view.camera.width, view.camera.height, out.image, target);
  const GaussianGrads gg = render_backward(*be, view.camera, gw, {}, out, L.d_image);
  auto down = [&](const Tensor& t, int cols) {
    const std::vector<float> v = be->read(t);
    Eigen::MatrixXd m(g.size(), cols);
    for (int i = 0; i < g.size(); ++i)
      for (int c = 0; c < cols; ++c) m(i, c) = v[size_t(i) * cols + c];
    return m;
  };
  WorldGradients wg;
  wg.means = down(gg.means, 3), wg.covs = down(gg.covs, 6), wg.opacity = down(gg.opacity, 1), wg.colour = down(gg.colour, 3);
  const BindingGradients bg = bind_backward(V, s.F, g, pose, wg);
  // Tolerance: colour 1 %; the geometric fields 20 %: the rasteriser's α ≥ 1/255 cut-off (the skip and the tile
  // boxes) makes the loss jump where a Gaussian's tail crosses it, and central differences with these steps see the
  // jumps — measured on this scene +10-13 % on the world means and covariances and 3-14 % through the binding,
  // against 0.05 % for the colours, which move no cut-off. test_splat_chain shows in double that it is the cut-off
  // (without it, or with steps too small to cross one, the chain agrees to 1e-8). What this test catches on the
  // float ref backend: a sign, a field's gradient missing or off by a factor well above 1.2.
  auto check = [&](const std::string& what, Eigen::MatrixXd& x, const Eigen::MatrixXd& grad, double h,
                   const std::function<double()>& f, double tol = 0.2) {
    // Along the gradient itself (largest step h): a random direction's derivative is a small sum of cancelling
    // terms, which the rasteriser's cut-offs (α < 1/255, tile boxes) would swamp.
    const Eigen::MatrixXd d = grad / grad.cwiseAbs().maxCoeff();
    const Eigen::MatrixXd x0 = x;
    x = x0 + h * d;
    const double lp = f();
    x = x0 - h * d;
    const double lm = f();
    x = x0;
    const double numeric = (lp - lm) / (2 * h), analytic = (grad.array() * d.array()).sum();
    EXPECT_GT(analytic, 0) << what;  // along the gradient
    EXPECT_NEAR(numeric, analytic, tol * std::abs(analytic)) << what;
    RecordProperty(what, std::to_string(numeric) + " vs " + std::to_string(analytic));
  };
  Eigen::MatrixXd m;
  m = g.colour;
  check("colour", m, bg.params.colour, 1e-2, [&] { BoundGaussians t = g; t.colour = m; return loss(t, V); }, 0.01);
  m = g.opacity;
  check("opacity", m, bg.params.opacity, 1e-2, [&] { BoundGaussians t = g; t.opacity = m; return loss(t, V); });
  m = g.log_scale;
  check("log_scale", m, bg.params.log_scale, 1e-3, [&] { BoundGaussians t = g; t.log_scale = m; return loss(t, V); });
  m = g.bary;
  check("bary", m, bg.params.bary, 1e-2, [&] { BoundGaussians t = g; t.bary = m; return loss(t, V); });
  m = g.offset;
  check("offset", m, bg.params.offset, 2e-2, [&] { BoundGaussians t = g; t.offset = m; return loss(t, V); });
  m = g.rotation;
  check("rotation", m, bg.params.rotation, 3e-2, [&] { BoundGaussians t = g; t.rotation = m; return loss(t, V); });
  m = V;
  check("vertices", m, bg.vertices, 2e-2, [&] { return loss(g, m); });
  // The rasteriser alone, in world space: means and the six covariance entries.
  const WorldGaussians w0 = bind(V, s.F, g, pose);
  auto world_loss = [&](const WorldGaussians& w) {
    const GaussiansWorld t = upload(w);
    const RenderOutput o = render(*be, view.camera, t, {});
    return ssim_loss(*be, view.camera.width, view.camera.height, o.image, target).value;
  };
  m = w0.means;
  check("world.means", m, wg.means, 1e-2, [&] { WorldGaussians t = w0; t.means = m; return world_loss(t); });
  m = w0.covs;
  const double cov_step = 1e-2 * w0.covs.cwiseAbs().maxCoeff();
  check("world.covs", m, wg.covs, cov_step, [&] { WorldGaussians t = w0; t.covs = m; return world_loss(t); });
  Eigen::MatrixXd diag_only = wg.covs;
  diag_only.col(1).setZero(), diag_only.col(2).setZero(), diag_only.col(4).setZero();
  m = w0.covs;
  check("world.covs_diagonal", m, diag_only, cov_step, [&] { WorldGaussians t = w0; t.covs = m; return world_loss(t); });
}

}  // namespace
}  // namespace ratbody::splat
