// L_s on the backends: the kernels silhouette_loss + silhouette_loss_reduce against kernels_ref/silhouette_loss.hpp
// on fresh random inputs (points partly outside the images and behind cameras, empty camera slots), the same
// bytes on repeated vk runs, the reference's gradient against central differences in double, the batch API
// (model::SilhouetteBatch) on both backends against the host definition model::silhouette_loss on masks seen
// through a real Anipose calibration, and bad sizes rejected with the operand named.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <random>

#include "kernels_ref/silhouette_loss.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/check.hpp"
#include "ratbody/error.hpp"
#include "ratbody/model/silhouette_batch.hpp"
#include "ratbody/model/silhouette_loss.hpp"
#include "ratbody/data/calibration.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

namespace {

// A random camera about 400 mm from the origin looking at it, W × H pixels, with distortion.
model::PinholeCamera random_camera(std::mt19937_64& rng, int W, int H) {
  std::uniform_real_distribution<double> u(-1, 1);
  model::PinholeCamera c;
  c.width = W, c.height = H;
  const double f = 0.9 * W * (1 + 0.1 * u(rng));
  c.K << f, 0.3 * u(rng), 0.5 * (W - 1) + 2 * u(rng), 0, f * (1 + 0.05 * u(rng)), 0.5 * (H - 1) + 2 * u(rng), 0, 0, 1;
  c.k1 = -0.1 + 0.05 * u(rng), c.k2 = 0.02 * u(rng), c.p1 = 0.002 * u(rng), c.p2 = 0.002 * u(rng), c.k3 = 0.003 * u(rng);
  c.R = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  c.t = Eigen::Vector3d(10 * u(rng), 10 * u(rng), 400 + 30 * u(rng));
  return c;
}

// The exact distance (pixels) to a random rectangle: a distance transform of a box-shaped mask.
std::vector<float> random_distance(std::mt19937_64& rng, int W, int H) {
  std::uniform_real_distribution<double> u(0, 1);
  const double x0 = W * (0.2 + 0.3 * u(rng)), x1 = x0 + W * 0.3 * u(rng), y0 = H * (0.2 + 0.3 * u(rng)),
               y1 = y0 + H * 0.3 * u(rng);
  std::vector<float> d(size_t(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double dx = std::max({x0 - x, 0.0, x - x1}), dy = std::max({y0 - y, 0.0, y - y1});
      d[size_t(y) * W + x] = float(std::sqrt(dx * dx + dy * dy));
    }
  return d;
}

// frames × views random views (sizes 24..64 × 18..48 px); with `gaps`, some frames have fewer views.
std::vector<std::vector<model::SilhouetteView>> random_views(int frames, int views, uint64_t seed, bool gaps) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<model::SilhouetteView>> out(frames);
  for (int f = 0; f < frames; ++f) {
    const int count = gaps && views > 1 && f % 3 == 1 ? views - 1 - f % 2 : views;
    for (int v = 0; v < count; ++v) {
      const int W = 24 + int(rng() % 41), H = 18 + int(rng() % 31);
      model::SilhouetteView sv;
      sv.camera = random_camera(rng, W, H);
      sv.distance = random_distance(rng, W, H);
      out[f].push_back(std::move(sv));
    }
  }
  return out;
}

// Points around the origin (sigma 150 mm: many project outside the images), and every 13th point of a frame
// placed behind one of its cameras (z_c between −100 and 1 mm).
std::vector<Eigen::MatrixXd> random_points(const std::vector<std::vector<model::SilhouetteView>>& views, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 150);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::MatrixXd> out;
  for (const auto& fv : views) {
    Eigen::MatrixXd X(n, 3);
    for (int j = 0; j < n; ++j) {
      X.row(j) << g(rng), g(rng), g(rng);
      if (j % 13 == 5 && !fv.empty()) {
        const auto& c = fv[j % fv.size()].camera;
        const Eigen::Vector3d xc(60 * (u(rng) - 0.5), 60 * (u(rng) - 0.5), -100 + 101 * u(rng) - 0.5);
        X.row(j) = (c.R.transpose() * (xc - c.t)).transpose();
      }
    }
    out.push_back(X);
  }
  return out;
}

struct Packed {
  std::vector<float> cameras, dt, x;
  uint32_t views = 0;
};

// The op's inputs, laid out as model::SilhouetteBatch lays them out (empty slots for missing views).
Packed pack(const std::vector<std::vector<model::SilhouetteView>>& views, const std::vector<Eigen::MatrixXd>& X) {
  Packed p;
  for (const auto& f : views) p.views = std::max<uint32_t>(p.views, uint32_t(f.size()));
  for (size_t f = 0; f < views.size(); ++f) {
    for (uint32_t v = 0; v < p.views; ++v) {
      float r[kSilhouetteCameraFloats];
      if (v >= views[f].size()) {
        ref::silhouette_empty_record(r);
      } else {
        const auto& c = views[f][v].camera;
        double K[9], d[5] = {c.k1, c.k2, c.p1, c.p2, c.k3}, R[9], t[3];
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) K[3 * i + j] = c.K(i, j), R[3 * i + j] = c.R(i, j);
          t[i] = c.t(i);
        }
        ref::silhouette_camera_record(K, d, R, t, c.width, c.height, uint32_t(p.dt.size()), r);
        p.dt.insert(p.dt.end(), views[f][v].distance.begin(), views[f][v].distance.end());
      }
      p.cameras.insert(p.cameras.end(), r, r + kSilhouetteCameraFloats);
    }
    for (Eigen::Index j = 0; j < X[f].rows(); ++j)
      for (int a = 0; a < 3; ++a) p.x.push_back(float(X[f](j, a)));
  }
  return p;
}

// Output: the loss (2 per frame) or the gradient (frames × n × 3), compared apart: the loss sums are orders of
// magnitude larger than the gradient's entries and would hide an error in them.
KernelCase ls_case(uint32_t frames, uint32_t n, uint32_t views, uint64_t seed, bool gradient) {
  const auto v = random_views(int(frames), int(views), seed, true);
  const Packed p = pack(v, random_points(v, int(n), seed + 1));
  KernelCase kc;
  kc.inputs = {p.cameras, p.dt, p.x};
  kc.output_size = gradient ? size_t(3) * frames * n : 2 * frames;
  kc.run = [=, vv = p.views](Backend& be, std::vector<Tensor>& in, Tensor& out) {
    Tensor other = be.tensor(gradient ? 2 * frames : size_t(3) * frames * n);
    be.silhouette_loss({frames, n, vv}, in[0], in[1], in[2], gradient ? other : out, gradient ? out : other);
  };
  return kc;
}

// The distance of (u, v) to the nearest pixel-grid line (where the bilinear field has its kinks).
double grid_distance(const Eigen::Vector2d& uv) {
  return std::min(std::abs(uv.x() - std::round(uv.x())), std::abs(uv.y() - std::round(uv.y())));
}

// Moves every point whose projection into any of the views lies within `margin` px of a grid line (or of the
// z_c = 1 mm plane) by small random steps until none does: the loss is smooth around the result.
void away_from_kinks(const std::vector<model::SilhouetteView>& views, Eigen::MatrixXd& X, double margin, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 0.05);
  for (Eigen::Index j = 0; j < X.rows(); ++j)
    for (int tries = 0; tries < 1000; ++tries) {
      bool ok = true;
      for (const auto& v : views) {
        Eigen::Vector2d uv;
        const Eigen::Vector3d xc = v.camera.R * X.row(j).transpose() + v.camera.t;
        if (std::abs(xc.z() - 1.0) < 0.01) ok = false;
        if (v.camera.project(X.row(j).transpose(), uv) && grid_distance(uv) < margin) ok = false;
      }
      if (ok) break;
      X.row(j) += Eigen::RowVector3d(g(rng), g(rng), g(rng));
    }
}

}  // namespace

TEST(silhouette_loss, matches_reference) {
  struct S {
    uint32_t frames, n, views;
  };
  for (S s : {S{1, 5, 1}, S{2, 40, 3}, S{5, 157, 15}, S{64, 300, 15}}) {
    for (bool gradient : {false, true}) {
      const KernelCase kc = ls_case(s.frames, s.n, s.views, 1000 + 7 * s.n + s.views, gradient);
      const std::string label = std::string("silhouette_loss ") + (gradient ? "grad" : "loss") + " frames=" +
                                std::to_string(s.frames) + " n=" + std::to_string(s.n) + " views=" + std::to_string(s.views);
      test::expect_matches_reference(kc, 1e-10, label);
      test::expect_bitwise_reproducible(kc, label);
    }
  }
}

// The random cases reach every branch: points behind a camera, projections beyond the border and inside.
TEST(silhouette_loss, cases_cover_behind_outside_and_inside) {
  const auto v = random_views(8, 15, 77, true);
  const auto X = random_points(v, 157, 78);
  int behind = 0, outside = 0, inside = 0;
  for (size_t f = 0; f < v.size(); ++f)
    for (const auto& view : v[f])
      for (Eigen::Index j = 0; j < X[f].rows(); ++j) {
        Eigen::Vector2d uv;
        if (!view.camera.project(X[f].row(j).transpose(), uv)) {
          ++behind;
          continue;
        }
        const bool in = uv.x() >= 0 && uv.y() >= 0 && uv.x() <= view.camera.width - 1 && uv.y() <= view.camera.height - 1;
        (in ? inside : outside)++;
      }
  EXPECT_GT(behind, 100);
  EXPECT_GT(outside, 1000);
  EXPECT_GT(inside, 1000);
}

// The reference in double: the gradient is the derivative of the per-frame mean (points away from the kinks).
TEST(silhouette_loss, reference_gradient_matches_central_differences) {
  const int frames = 2, n = 12;
  auto views = random_views(frames, 4, 9, false);
  std::vector<Eigen::MatrixXd> X = random_points(views, n, 10);
  for (int f = 0; f < frames; ++f) away_from_kinks(views[f], X[f], 0.01, 11 + f);
  const Packed p = pack(views, X);
  std::vector<double> x(p.x.begin(), p.x.end());
  auto run = [&](const std::vector<double>& xs, std::vector<double>* grad) {
    std::vector<double> sums(size_t(frames) * n * 2), g(xs.size()), loss(2 * frames);
    ref::silhouette_point_sums<double>(frames, n, p.views, p.cameras.data(), p.dt.data(), xs.data(), sums.data(), g.data());
    ref::silhouette_frame_sums<double>(frames, n, sums.data(), loss.data(), g.data());
    if (grad) *grad = g;
    double total = 0;
    for (int f = 0; f < frames; ++f) total += loss[2 * f] / loss[2 * f + 1];
    return total;
  };
  std::vector<double> grad;
  run(x, &grad);
  double worst = 0, gmax = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-4;
    std::vector<double> a = x, b = x;
    a[i] += h, b[i] -= h;
    const double fd = (run(a, nullptr) - run(b, nullptr)) / (2 * h);
    worst = std::max(worst, std::abs(fd - grad[i]));
    gmax = std::max(gmax, std::abs(grad[i]));
  }
  EXPECT_GT(gmax, 1e-3);
  EXPECT_LT(worst, 1e-6 * std::max(1.0, gmax));
}

namespace {
// Views of a real 7-camera Anipose calibration (1440 × 1080) of a blob-shaped "rat": the mask is every pixel
// within a projected radius of a bent row of body points; OpenCV's distance transform (SilhouetteView::from_mask).
struct RealScene {
  std::vector<std::vector<model::SilhouetteView>> views;
  std::vector<Eigen::MatrixXd> points;
};

RealScene real_scene(int frames, int n) {
  const auto cal = data::read_calibration(std::string(RATBODY_SHARED_DIR) + "/fixtures/anipose/calibration_7cam.toml");
  std::vector<model::PinholeCamera> cams;
  for (const auto& c : cal.cameras) cams.push_back(model::PinholeCamera::from_calibration(c));
  // The point nearest to every camera's optical axis: where the cameras look.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const auto& c : cams) {
    const Eigen::Vector3d C = -c.R.transpose() * c.t, d = c.R.row(2).transpose();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P, rhs += P * C;
  }
  const Eigen::Vector3d centre = A.ldlt().solve(rhs);
  RealScene s;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (int f = 0; f < frames; ++f) {
    // A body of 20 points along a bent 200 mm line, 30 mm thick.
    std::vector<Eigen::Vector3d> body;
    const double bend = 0.3 * f, heading = 0.7 * f;
    for (int k = 0; k < 20; ++k) {
      const double a = (k / 19.0 - 0.5) * 200;
      body.push_back(centre + Eigen::Vector3d(a * std::cos(heading), a * std::sin(heading), bend * a * a / 200));
    }
    std::vector<model::SilhouetteView> fv;
    for (size_t v = 0; v < cams.size(); ++v) {
      if (f == 1 && v == 2) continue;  // a frame with a missing view
      const auto& c = cams[v];
      std::vector<unsigned char> mask(size_t(c.width) * c.height, 0);
      for (const auto& b : body) {
        Eigen::Vector2d uv;
        if (!c.project(b, uv)) continue;
        const double r = 30 * c.K(0, 0) / (c.R * b + c.t).z();
        for (int y = std::max(0, int(uv.y() - r)); y <= std::min(c.height - 1, int(uv.y() + r)); ++y)
          for (int x = std::max(0, int(uv.x() - r)); x <= std::min(c.width - 1, int(uv.x() + r)); ++x)
            if ((Eigen::Vector2d(x, y) - uv).squaredNorm() <= r * r) mask[size_t(y) * c.width + x] = 255;
      }
      fv.push_back(model::SilhouetteView::from_mask(c, mask));
    }
    Eigen::MatrixXd X(n, 3);
    for (int j = 0; j < n; ++j) X.row(j) = (body[j % body.size()] + 40 * Eigen::Vector3d(g(rng), g(rng), g(rng))).transpose();
    away_from_kinks(fv, X, 2e-3, 20 + f);
    s.views.push_back(std::move(fv));
    s.points.push_back(X);
  }
  return s;
}
}  // namespace

// The batch API on each backend gives model::silhouette_loss frame by frame, in one chunk or several.
TEST(silhouette_loss, batch_equals_the_host_definition_on_real_cameras) {
  const RealScene s = real_scene(3, 157);
  std::vector<double> want(3);
  std::vector<Eigen::MatrixXd> want_grad(3);
  for (int f = 0; f < 3; ++f) want[f] = model::silhouette_loss(s.views[f], s.points[f], &want_grad[f]);
  for (double w : want) EXPECT_GT(w, 1.0);  // the points are partly off the silhouettes
  for (auto& be : test::both_backends()) {
    std::vector<float> first_grad;
    for (size_t chunk : {model::SilhouetteBatch::kDefaultChunkFloats, size_t(11) << 20}) {
      model::SilhouetteBatch batch(*be, s.views, chunk);
      EXPECT_EQ(batch.chunks(), chunk == model::SilhouetteBatch::kDefaultChunkFloats ? 2 : 3) << be->name();
      const auto r = batch.evaluate(s.points);
      ASSERT_EQ(r.loss.size(), 3u);
      for (int f = 0; f < 3; ++f) {
        EXPECT_NEAR(r.loss[f], want[f], 2e-6 * want[f]) << be->name() << " frame " << f;
        EXPECT_EQ(r.pairs[f], long(157 * s.views[f].size())) << be->name() << " frame " << f;  // all in front
        const double scale = want_grad[f].cwiseAbs().maxCoeff();
        EXPECT_GT(scale, 0);
        EXPECT_LT((r.grad[f] - want_grad[f]).cwiseAbs().maxCoeff(), 2e-5 * scale) << be->name() << " frame " << f;
      }
      // Chunking does not change a frame's arithmetic: the same bytes.
      std::vector<float> g;
      for (const auto& m : r.grad)
        for (Eigen::Index i = 0; i < m.size(); ++i) g.push_back(float(m.data()[i]));
      if (first_grad.empty())
        first_grad = g;
      else
        EXPECT_EQ(0, std::memcmp(first_grad.data(), g.data(), g.size() * sizeof(float))) << be->name();
      // Frames 1 .. 2 alone (across the chunks' boundary when there are 3): the same bytes as in the full run.
      const auto part = batch.evaluate({s.points[1], s.points[2]}, 1);
      ASSERT_EQ(part.loss.size(), 2u);
      for (int f = 0; f < 2; ++f) {
        EXPECT_EQ(part.loss[f], r.loss[f + 1]) << be->name();
        EXPECT_EQ(part.grad[f], r.grad[f + 1]) << be->name();
      }
      EXPECT_THROW(batch.evaluate({s.points[1], s.points[2]}, 2), InputError);
      // A second evaluation reuses the uploaded distance transforms.
      auto moved = s.points;
      for (auto& m : moved) m.array() += 3.0;
      const auto r2 = batch.evaluate(moved);
      EXPECT_NEAR(r2.loss[0], model::silhouette_loss(s.views[0], moved[0]), 2e-6 * r2.loss[0]) << be->name();
    }
  }
}

TEST(silhouette_loss, batch_rejects_bad_inputs) {
  auto be = make_ref_backend();
  const auto v = random_views(3, 2, 4, false);
  model::SilhouetteBatch batch(*be, v);
  const auto X = random_points(v, 10, 5);
  EXPECT_THROW(batch.evaluate({X[0], X[1]}), InputError);
  EXPECT_THROW(batch.evaluate({X[0], X[1], Eigen::MatrixXd::Zero(9, 3)}), InputError);
  EXPECT_THROW(model::SilhouetteBatch(*be, v, 100), InputError);  // one frame exceeds a chunk
  auto bad = v;
  bad[1][0].distance.pop_back();
  EXPECT_THROW(model::SilhouetteBatch(*be, bad), InputError);
  // No views at all: loss 0, no pairs.
  model::SilhouetteBatch empty(*be, std::vector<std::vector<model::SilhouetteView>>(2));
  const auto r = empty.evaluate({X[0], X[1]});
  EXPECT_EQ(r.loss, std::vector<double>(2, 0.0));
  EXPECT_EQ(r.pairs, std::vector<long>(2, 0));
}

namespace {
std::string invalid_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(silhouette_loss, rejects_bad_sizes) {
  const auto v = random_views(2, 3, 6, false);
  const Packed p = pack(v, random_points(v, 4, 7));
  for (auto& be : test::both_backends()) {
    Tensor cams = be->tensor(p.cameras), dt = be->tensor(p.dt), x = be->tensor(p.x), loss = be->tensor(4), grad = be->tensor(24);
    const SilhouetteLossOp op{2, 4, 3};
    be->silhouette_loss(op, cams, dt, x, loss, grad);  // well formed: runs
    auto expect = [&](const std::function<void()>& f, const std::string& operand) {
      const std::string m = invalid_of(f);
      EXPECT_NE(m.find("silhouette_loss"), std::string::npos) << be->name() << ": " << m;
      EXPECT_NE(m.find(operand), std::string::npos) << be->name() << ": '" << m << "' does not name " << operand;
    };
    Tensor short_x = be->tensor(23), short_loss = be->tensor(3), short_grad = be->tensor(23);
    Tensor short_cams = be->tensor(p.cameras.size() - 1), big = be->tensor(p.cameras.size() + 4);
    expect([&] { be->silhouette_loss(op, cams, dt, short_x, loss, grad); }, "x");
    expect([&] { be->silhouette_loss(op, cams, dt, x, short_loss, grad); }, "loss");
    expect([&] { be->silhouette_loss(op, cams, dt, x, loss, short_grad); }, "grad");
    expect([&] { be->silhouette_loss(op, short_cams, dt, x, loss, grad); }, "cameras");
    expect([&] { be->silhouette_loss(op, big.slice(1, p.cameras.size()), dt, x, loss, grad); }, "cameras");
    expect([&] { be->silhouette_loss({2, 0, 3}, cams, dt, x, loss, grad); }, "n and views");
    expect([&] { be->silhouette_loss({2, 4, 2000}, cams, dt, x, loss, grad); }, "views");
  }
  // The ref backend checks the records against dt (the device trusts them).
  auto ref = make_ref_backend();
  std::vector<float> dt_short(p.dt.begin(), p.dt.end() - 1);
  Tensor cams = ref->tensor(p.cameras), dt = ref->tensor(dt_short), x = ref->tensor(p.x), loss = ref->tensor(4),
         grad = ref->tensor(24);
  const std::string m = invalid_of([&] { ref->silhouette_loss({2, 4, 3}, cams, dt, x, loss, grad); });
  EXPECT_NE(m.find("frame 1, view 2"), std::string::npos) << m;
}
