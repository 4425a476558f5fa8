// nn::EncoderLayer and nn::DecoderLayer (pre-norm): vk against ref, and the whole-layer gradients
// against central differences of the forward along a random direction (a tiny configuration).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "ratbody/nn/transformer.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;
using namespace ratbody::nn;

namespace {

constexpr uint32_t kBatch = 2, kKeys = 5, kQueries = 6, kD = 8, kHeads = 2, kHidden = 16;

std::vector<float> keep_mask() {
  std::vector<float> k(kBatch * kKeys, 1.0f);
  k[3] = 0.0f;  // frame 0 misses keypoint 3
  return k;
}

struct DecoderRun {
  std::vector<float> y, dq, dmem, dw_fc1, dgamma2, dwq_cross;
};

DecoderRun run_decoder(Backend& be) {
  auto layer = DecoderLayer::create(be, kD, kHeads, kHidden, 3);
  Tensor q = be.tensor(random_vector(kBatch * kQueries * kD, 1)), mem = be.tensor(random_vector(kBatch * kKeys * kD, 2));
  Tensor keep = be.tensor(keep_mask()), y = be.tensor(kBatch * kQueries * kD), dy = be.tensor(random_vector(y.size(), 3));
  Tensor dq = be.tensor(q.size()), dmem = be.tensor(mem.size());
  DecoderLayer::Cache c;
  layer.forward(be, kBatch, kQueries, kKeys, q, mem, &keep, y, c);
  layer.backward(be, kBatch, kQueries, kKeys, q, mem, &keep, c, dy, dq, dmem);
  return {be.read(y), be.read(dq), be.read(dmem), be.read(layer.ffn.fc1.grad_weight), be.read(layer.ln2.grad_gamma),
          be.read(layer.cross_attn.q.grad_weight)};
}

// Directional derivative check: inputs (and one parameter, through `param`) moved along u.
double fd_check(const std::function<double(double)>& loss, double analytic, const char* what) {
  const double h = 1e-2, fd = (loss(h) - loss(-h)) / (2 * h);
  EXPECT_NEAR(analytic, fd, 3e-3 * std::max(1.0, std::abs(fd))) << what << ": analytic " << analytic << " fd " << fd;
  return fd;
}

}  // namespace

TEST(nn_transformer, decoder_layer_vk_matches_ref) {
  auto vk = ratbody::test::vk_backend();
  auto ref = ratbody::test::ref_backend();
  DecoderRun a = run_decoder(*vk), b = run_decoder(*ref);
  EXPECT_LE(normalised_error(a.y, b.y), 1e-10);
  EXPECT_LE(normalised_error(a.dq, b.dq), 1e-9);
  EXPECT_LE(normalised_error(a.dmem, b.dmem), 1e-9);
  EXPECT_LE(normalised_error(a.dw_fc1, b.dw_fc1), 1e-9);
  EXPECT_LE(normalised_error(a.dgamma2, b.dgamma2), 1e-9);
  EXPECT_LE(normalised_error(a.dwq_cross, b.dwq_cross), 1e-9);
}

TEST(nn_transformer, encoder_layer_vk_matches_ref) {
  std::vector<std::vector<float>> out[2];
  int i = 0;
  for (auto& be : ratbody::test::both_backends()) {
    auto layer = EncoderLayer::create(*be, kD, kHeads, kHidden, 5);
    Tensor x = be->tensor(random_vector(kBatch * kKeys * kD, 1)), keep = be->tensor(keep_mask());
    Tensor y = be->tensor(x.size()), dy = be->tensor(random_vector(x.size(), 2)), dx = be->tensor(x.size());
    EncoderLayer::Cache c;
    layer.forward(*be, kBatch, kKeys, x, &keep, y, c);
    layer.backward(*be, kBatch, kKeys, x, &keep, c, dy, dx);
    out[i++] = {be->read(y), be->read(dx), be->read(layer.attn.v.grad_weight), be->read(layer.ln1.grad_beta)};
  }
  for (size_t k = 0; k < out[0].size(); ++k) EXPECT_LE(normalised_error(out[0][k], out[1][k]), 1e-9) << "output " << k;
}

TEST(nn_transformer, decoder_layer_gradients_match_central_differences) {
  auto be = ratbody::test::ref_backend();
  auto layer = DecoderLayer::create(*be, kD, kHeads, kHidden, 3);
  auto q0 = random_vector(kBatch * kQueries * kD, 1), m0 = random_vector(kBatch * kKeys * kD, 2);
  auto w = random_vector(q0.size(), 3);
  auto p0 = be->read(layer.ffn.fc1.weight);
  auto uq = random_vector(q0.size(), 4), um = random_vector(m0.size(), 5), up = random_vector(p0.size(), 6);
  Tensor keep = be->tensor(keep_mask());
  auto loss = [&](double h) {
    std::vector<float> q(q0.size()), m(m0.size()), p(p0.size());
    for (size_t i = 0; i < q.size(); ++i) q[i] = float(q0[i] + h * uq[i]);
    for (size_t i = 0; i < m.size(); ++i) m[i] = float(m0[i] + h * um[i]);
    for (size_t i = 0; i < p.size(); ++i) p[i] = float(p0[i] + h * up[i]);
    be->write(layer.ffn.fc1.weight, p);
    Tensor tq = be->tensor(q), tm = be->tensor(m), y = be->tensor(q.size());
    DecoderLayer::Cache c;
    layer.forward(*be, kBatch, kQueries, kKeys, tq, tm, &keep, y, c);
    auto yv = be->read(y);
    double l = 0;
    for (size_t i = 0; i < yv.size(); ++i) l += double(w[i]) * yv[i];
    return l;
  };
  be->write(layer.ffn.fc1.weight, p0);
  Tensor tq = be->tensor(q0), tm = be->tensor(m0), y = be->tensor(q0.size()), dy = be->tensor(w);
  Tensor dq = be->tensor(q0.size()), dm = be->tensor(m0.size());
  DecoderLayer::Cache c;
  layer.forward(*be, kBatch, kQueries, kKeys, tq, tm, &keep, y, c);
  layer.backward(*be, kBatch, kQueries, kKeys, tq, tm, &keep, c, dy, dq, dm);
  auto gq = be->read(dq), gm = be->read(dm), gp = be->read(layer.ffn.fc1.grad_weight);
  double analytic = 0;
  for (size_t i = 0; i < gq.size(); ++i) analytic += double(gq[i]) * uq[i];
  for (size_t i = 0; i < gm.size(); ++i) analytic += double(gm[i]) * um[i];
  for (size_t i = 0; i < gp.size(); ++i) analytic += double(gp[i]) * up[i];
  fd_check(loss, analytic, "decoder layer");
}

TEST(nn_transformer, encoder_layer_gradients_match_central_differences) {
  // Self-attention reads its input as queries and as keys/values: both gradient paths are summed.
  auto be = ratbody::test::ref_backend();
  auto layer = EncoderLayer::create(*be, kD, kHeads, kHidden, 9);
  auto x0 = random_vector(kBatch * kKeys * kD, 1), w = random_vector(x0.size(), 2), ux = random_vector(x0.size(), 3);
  Tensor keep = be->tensor(keep_mask());
  auto loss = [&](double h) {
    std::vector<float> x(x0.size());
    for (size_t i = 0; i < x.size(); ++i) x[i] = float(x0[i] + h * ux[i]);
    Tensor tx = be->tensor(x), y = be->tensor(x.size());
    EncoderLayer::Cache c;
    layer.forward(*be, kBatch, kKeys, tx, &keep, y, c);
    auto yv = be->read(y);
    double l = 0;
    for (size_t i = 0; i < yv.size(); ++i) l += double(w[i]) * yv[i];
    return l;
  };
  Tensor tx = be->tensor(x0), y = be->tensor(x0.size()), dy = be->tensor(w), dx = be->tensor(x0.size());
  EncoderLayer::Cache c;
  layer.forward(*be, kBatch, kKeys, tx, &keep, y, c);
  layer.backward(*be, kBatch, kKeys, tx, &keep, c, dy, dx);
  auto g = be->read(dx);
  double analytic = 0;
  for (size_t i = 0; i < g.size(); ++i) analytic += double(g[i]) * ux[i];
  fd_check(loss, analytic, "encoder layer");
}
