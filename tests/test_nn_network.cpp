// nn::Network (the RatBodyFormer core) on a tiny configuration: a whole-model gradient check against central
// differences, the gradients with respect to the inputs f_p, f_b (central differences, vk against ref, exact
// zeros for masked keypoints), and 100 AdamW training steps on the masked L_3D loss that agree between vk and ref and are
// bitwise identical between two vk runs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "ratbody/nn/adamw.hpp"
#include "ratbody/nn/network.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;
using namespace ratbody::nn;

namespace {

const Network::Shape kShape{4, 10, 20};  // 4 frames, 10 keypoints, 20 surface points

NetworkConfig tiny() {
  NetworkConfig c;
  c.d = 16;
  c.heads = 2;
  c.hidden = 32;
  c.encoder_layers = 1;
  c.decoder_layers = 2;
  c.token_features = 3 + 8;
  c.seed = 42;
  return c;
}

struct Data {
  std::vector<float> f_p, f_b, keep, target, mask;
};

Data data() {
  Data d;
  const uint32_t F = tiny().token_features;
  d.f_p = random_vector(size_t(kShape.batch) * kShape.keypoints * F, 1);
  d.f_b = random_vector(size_t(kShape.batch) * kShape.points * F, 2);
  d.keep.assign(size_t(kShape.batch) * kShape.keypoints, 1.0f);
  d.keep[2] = d.keep[kShape.keypoints + 7] = 0.0f;  // two missing keypoints
  d.target = random_vector(size_t(kShape.batch) * kShape.points * 3, 3);
  d.mask.assign(size_t(kShape.batch) * kShape.points, 1.0f);
  for (uint32_t j = 0; j < kShape.points; j += 3) d.mask[j] = 0.0f;  // frame 0's rat lacks a third of the points
  return d;
}

// L_3D: the mean distance over the masked points; returns the loss and leaves its gradient in `grad`.
double l3d(Backend& be, const Tensor& delta, const Tensor& target, const Tensor& mask, const std::vector<float>& m,
           Tensor& grad) {
  double count = 0;
  for (float v : m) count += v;
  const uint32_t n = kShape.batch * kShape.points;
  Tensor dist = be.tensor(n);
  be.point_l2({n, float(1.0 / count)}, delta, target, mask, dist, grad);
  double loss = 0;
  for (float v : be.read(dist)) loss += v;
  return loss / count;
}

std::vector<double> train(Backend& be, int steps, std::vector<float>* final_head = nullptr) {
  Network net(be, tiny());
  auto params = net.parameters();
  AdamW opt(be, params, {.weight_decay = 0.01f});
  Data d = data();
  Tensor fp = be.tensor(d.f_p), fb = be.tensor(d.f_b), keep = be.tensor(d.keep), target = be.tensor(d.target),
         mask = be.tensor(d.mask);
  Tensor delta = be.tensor(d.target.size()), grad = be.tensor(d.target.size());
  std::vector<double> curve;
  for (int s = 0; s < steps; ++s) {
    Network::Cache c;
    net.forward(be, kShape, fp, fb, &keep, delta, c);
    curve.push_back(l3d(be, delta, target, mask, d.mask, grad));
    net.backward(be, kShape, fp, fb, &keep, c, grad);
    opt.step(be, 3e-3f);
  }
  if (final_head) *final_head = be.read(*params.back().value);
  return curve;
}

}  // namespace

TEST(nn_network, whole_model_gradient_matches_central_differences) {
  // L = sum w * delta along a random direction of every parameter at once.
  auto be = ratbody::test::ref_backend();
  Network net(*be, tiny());
  auto params = net.parameters();
  Data d = data();
  Tensor fp = be->tensor(d.f_p), fb = be->tensor(d.f_b), keep = be->tensor(d.keep);
  auto w = random_vector(d.target.size(), 7);
  std::vector<std::vector<float>> p0, u;
  for (size_t i = 0; i < params.size(); ++i) {
    p0.push_back(be->read(*params[i].value));
    u.push_back(random_vector(p0.back().size(), 100 + i));
  }
  auto loss = [&](double h) {
    for (size_t i = 0; i < params.size(); ++i) {
      std::vector<float> v(p0[i].size());
      for (size_t k = 0; k < v.size(); ++k) v[k] = float(p0[i][k] + h * u[i][k]);
      be->write(*params[i].value, v);
    }
    Tensor delta = be->tensor(d.target.size());
    Network::Cache c;
    net.forward(*be, kShape, fp, fb, &keep, delta, c);
    double l = 0;
    auto dv = be->read(delta);
    for (size_t k = 0; k < dv.size(); ++k) l += double(w[k]) * dv[k];
    return l;
  };
  // h = 1e-2 is past the linear range when every parameter moves at once (0.9 % off); 1e-3 is not.
  const double h = 1e-3, fd = (loss(h) - loss(-h)) / (2 * h);
  loss(0);  // restore the parameters
  Tensor delta = be->tensor(d.target.size()), dd = be->tensor(w);
  Network::Cache c;
  net.forward(*be, kShape, fp, fb, &keep, delta, c);
  net.backward(*be, kShape, fp, fb, &keep, c, dd);
  double analytic = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    auto g = be->read(*params[i].grad);
    for (size_t k = 0; k < g.size(); ++k) analytic += double(g[k]) * u[i][k];
  }
  EXPECT_GT(params.size(), 40u);
  EXPECT_NEAR(analytic, fd, 5e-3 * std::max(1.0, std::abs(fd))) << "analytic " << analytic << " fd " << fd;
}

namespace {

// df_p, df_b (and delta) for L = sum w * delta on one backend.
struct InputGrads {
  std::vector<float> delta, df_p, df_b;
};
InputGrads input_grads(Backend& be, const Data& d, const std::vector<float>& w) {
  Network net(be, tiny());
  Tensor fp = be.tensor(d.f_p), fb = be.tensor(d.f_b), keep = be.tensor(d.keep);
  Tensor delta = be.tensor(d.target.size()), dd = be.tensor(w);
  // NaN-poisoned: backward must write every entry.
  Tensor dfp = be.tensor(std::vector<float>(d.f_p.size(), NAN)), dfb = be.tensor(std::vector<float>(d.f_b.size(), NAN));
  Network::Cache c;
  net.forward(be, kShape, fp, fb, &keep, delta, c);
  net.backward(be, kShape, fp, fb, &keep, c, dd, &dfp, &dfb);
  return {be.read(delta), be.read(dfp), be.read(dfb)};
}

// The rows of the f_p gradient of keypoints that keep masks, and the largest |entry| of the others.
void expect_masked_rows_zero(const Data& d, const std::vector<float>& df_p, const char* backend) {
  const uint32_t F = tiny().token_features;
  double kept_max = 0;
  for (size_t r = 0; r < d.keep.size(); ++r)
    for (uint32_t c = 0; c < F; ++c) {
      const float g = df_p[r * F + c];
      if (d.keep[r] == 0.0f)
        EXPECT_EQ(g, 0.0f) << backend << ": masked keypoint row " << r << " col " << c;
      else
        kept_max = std::max(kept_max, double(std::abs(g)));
    }
  EXPECT_GT(kept_max, 1e-3) << backend << ": the kept keypoints' gradient is (nearly) zero";
}

}  // namespace

TEST(nn_network, input_gradients_match_central_differences) {
  // L = sum w * delta, f_p and f_b moved (separately) along random directions; double differences of the
  // float forward, as the parameter check above.
  auto be = ratbody::test::ref_backend();
  Network net(*be, tiny());
  Data d = data();
  Tensor keep = be->tensor(d.keep);
  auto w = random_vector(d.target.size(), 7);
  const auto up = random_vector(d.f_p.size(), 11), ub = random_vector(d.f_b.size(), 12);
  auto loss = [&](double hp, double hb) {
    std::vector<float> p(d.f_p.size()), b(d.f_b.size());
    for (size_t k = 0; k < p.size(); ++k) p[k] = float(d.f_p[k] + hp * up[k]);
    for (size_t k = 0; k < b.size(); ++k) b[k] = float(d.f_b[k] + hb * ub[k]);
    Tensor fp = be->tensor(p), fb = be->tensor(b), delta = be->tensor(d.target.size());
    Network::Cache c;
    net.forward(*be, kShape, fp, fb, &keep, delta, c);
    double l = 0;
    auto dv = be->read(delta);
    for (size_t k = 0; k < dv.size(); ++k) l += double(w[k]) * dv[k];
    return l;
  };
  const double h = 1e-2;
  const double fd_p = (loss(h, 0) - loss(-h, 0)) / (2 * h), fd_b = (loss(0, h) - loss(0, -h)) / (2 * h);
  Tensor fp = be->tensor(d.f_p), fb = be->tensor(d.f_b), delta = be->tensor(d.target.size()), dd = be->tensor(w);
  Tensor dfp = be->tensor(d.f_p.size()), dfb = be->tensor(d.f_b.size());
  Network::Cache c;
  net.forward(*be, kShape, fp, fb, &keep, delta, c);
  net.backward(*be, kShape, fp, fb, &keep, c, dd, &dfp, &dfb);
  const auto gp = be->read(dfp), gb = be->read(dfb);
  double an_p = 0, an_b = 0;
  for (size_t k = 0; k < gp.size(); ++k) an_p += double(gp[k]) * up[k];
  for (size_t k = 0; k < gb.size(); ++k) an_b += double(gb[k]) * ub[k];
  // Both directional derivatives are O(1) here; a zero or wrong gradient misses by far more than the bound.
  EXPECT_GT(std::abs(fd_p), 0.05);
  EXPECT_GT(std::abs(fd_b), 0.05);
  EXPECT_NEAR(an_p, fd_p, 3e-3 * std::max(1.0, std::abs(fd_p))) << "f_p: analytic " << an_p << " fd " << fd_p;
  EXPECT_NEAR(an_b, fd_b, 3e-3 * std::max(1.0, std::abs(fd_b))) << "f_b: analytic " << an_b << " fd " << fd_b;
  expect_masked_rows_zero(d, gp, "ref");
}

TEST(nn_network, input_gradients_vk_match_ref) {
  auto vk = ratbody::test::vk_backend();
  auto ref = ratbody::test::ref_backend();
  const Data d = data();
  const auto w = random_vector(d.target.size(), 7);
  const InputGrads a = input_grads(*vk, d, w), b = input_grads(*ref, d, w);
  for (const auto* v : {&a.df_p, &a.df_b})
    for (float x : *v) ASSERT_FALSE(std::isnan(x)) << "vk left an input gradient unwritten";
  EXPECT_LE(normalised_error(a.delta, b.delta), 1e-10);
  EXPECT_LE(normalised_error(a.df_p, b.df_p), 1e-9);
  EXPECT_LE(normalised_error(a.df_b, b.df_b), 1e-9);
  expect_masked_rows_zero(d, a.df_p, "vk");
  expect_masked_rows_zero(d, b.df_p, "ref");
  double norm_b = 0;
  for (float x : b.df_b) norm_b += double(x) * x;
  EXPECT_GT(norm_b, 1e-6) << "the f_b gradient is zero: the comparison tests nothing";
  // Twice on vk: the same bytes (no atomics).
  auto vk2 = ratbody::test::vk_backend();
  const InputGrads a2 = input_grads(*vk2, d, w);
  EXPECT_EQ(0, std::memcmp(a.df_p.data(), a2.df_p.data(), a.df_p.size() * 4));
  EXPECT_EQ(0, std::memcmp(a.df_b.data(), a2.df_b.data(), a.df_b.size() * 4));
}

TEST(nn_network, training_curves_agree_between_backends_and_runs) {
  auto vk1 = ratbody::test::vk_backend();
  auto vk2 = ratbody::test::vk_backend();
  auto ref = ratbody::test::ref_backend();
  std::vector<float> head1, head2;
  auto a = train(*vk1, 100, &head1), b = train(*vk2, 100, &head2), r = train(*ref, 100);
  for (int s = 0; s < 100; ++s) {
    EXPECT_EQ(a[s], b[s]) << "step " << s << ": two vk runs differ";
    EXPECT_LE(std::abs(a[s] - r[s]) / r[s], 1e-3) << "step " << s << ": vk " << a[s] << " ref " << r[s];
  }
  EXPECT_EQ(0, std::memcmp(head1.data(), head2.data(), head1.size() * 4)) << "final weights differ between vk runs";
  EXPECT_LT(r.back(), 0.8 * r.front()) << "the loss did not go down: " << r.front() << " -> " << r.back();
}
