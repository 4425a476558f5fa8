// L_p on the backends: the kernels position_consistency and position_consistency_gather against
// kernels_ref/position_consistency.hpp on fresh random inputs, the reference's gradient against central
// differences in double, the reference against the model's own L_p (src/model/position_consistency), and
// bad tables rejected.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <bit>
#include <cstring>
#include <random>

#include "kernels_ref/position_consistency.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/check.hpp"
#include "ratbody/model/position_consistency.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;

namespace {

// n points with random neighbour triples (distinct, not the point), weights and offsets.
ref::PositionConsistencyTables random_tables(uint32_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 1.5);
  std::vector<std::array<int, 3>> nb(n);
  std::vector<double> w(3 * n), eta(n);
  for (uint32_t j = 0; j < n; ++j) {
    int got = 0;
    while (got < 3) {
      const int k = int(rng() % n);
      bool ok = uint32_t(k) != j;
      for (int q = 0; q < got; ++q) ok = ok && nb[j][q] != k;
      if (ok) nb[j][got++] = k;
    }
    for (int q = 0; q < 3; ++q) w[3 * j + q] = u(rng);
    eta[j] = 0.5 * (u(rng) - 0.5);
  }
  return ref::position_consistency_tables(n, nb, w, eta);
}

std::vector<float> as_floats(const std::vector<uint32_t>& w) {
  std::vector<float> f(w.size());
  std::memcpy(f.data(), w.data(), w.size() * sizeof(float));
  return f;
}

// Output: dist (frames × n) then grad (frames × n × 3).
KernelCase lp_case(uint32_t frames, uint32_t n, uint64_t seed) {
  const auto t = random_tables(n, seed);
  KernelCase kc;
  kc.inputs = {as_floats(t.neighbours), t.coef, as_floats(t.user_offset), as_floats(t.users),
               random_vector(size_t(frames) * n * 3, seed + 1, -2.0f, 2.0f)};
  kc.output_size = size_t(frames) * n * 4;
  kc.run = [=](Backend& be, std::vector<Tensor>& in, Tensor& out) {
    Tensor dist = out.slice(0, size_t(frames) * n), grad = out.slice(size_t(frames) * n, size_t(frames) * n * 3);
    be.position_consistency({frames, n, 1.0f / float(n)}, {in[0], in[1], in[2], in[3]}, in[4], dist, grad);
  };
  return kc;
}

}  // namespace

TEST(position_consistency, matches_reference) {
  for (auto [frames, n] : {std::pair{1u, 7u}, {3u, 157u}, {64u, 300u}}) {
    const KernelCase kc = lp_case(frames, n, 100 + n);
    const std::string label = "position_consistency frames=" + std::to_string(frames) + " n=" + std::to_string(n);
    test::expect_matches_reference(kc, 1e-10, label);
    test::expect_bitwise_reproducible(kc, label);
  }
}

// The reference in double: the gathered gradient is the derivative of scale · Σ dist.
TEST(position_consistency, reference_gradient_matches_central_differences) {
  const uint32_t frames = 2, n = 9;
  const auto t = random_tables(n, 5);
  const std::vector<double> coef(t.coef.begin(), t.coef.end());
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-2, 2);
  std::vector<double> x(size_t(frames) * n * 3), dist(size_t(frames) * n), terms(size_t(frames) * n * 16),
      grad(x.size());
  for (double& v : x) v = u(rng);
  const double scale = 0.37;
  auto loss = [&](const std::vector<double>& p) {
    std::vector<double> d(dist.size()), tt(terms.size());
    ref::position_consistency_terms<double>(frames, n, t.neighbours.data(), coef.data(), p.data(), scale, d.data(), tt.data());
    double s = 0;
    for (double v : d) s += v;
    return scale * s;
  };
  ref::position_consistency_terms<double>(frames, n, t.neighbours.data(), coef.data(), x.data(), scale, dist.data(), terms.data());
  ref::position_consistency_gather<double>(frames, n, t.user_offset.data(), t.users.data(), terms.data(), grad.data());
  double worst = 0, gmax = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-6;
    std::vector<double> p = x, q = x;
    p[i] += h, q[i] -= h;
    const double fd = (loss(p) - loss(q)) / (2 * h);
    worst = std::max(worst, std::abs(fd - grad[i]));
    gmax = std::max(gmax, std::abs(grad[i]));
  }
  EXPECT_GT(gmax, 1e-3);
  EXPECT_LT(worst, 1e-7 * std::max(1.0, gmax));
}

// The kernels' L_p is the model's L_p (the loss and the gradient of model::PositionConsistency).
TEST(position_consistency, reference_equals_the_models_loss) {
  const int N = 40;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd reference(N, 3), x(N, 3);
  for (int j = 0; j < N; ++j)
    for (int d = 0; d < 3; ++d) reference(j, d) = g(rng) * (d == 0 ? 3.0 : 1.0);
  x = 1.3 * reference + 0.1 * Eigen::MatrixXd::NullaryExpr(N, 3, [&] { return g(rng); });
  const auto pc = model::PositionConsistency::build(reference);
  std::vector<double> w(3 * N), eta(N);
  for (int j = 0; j < N; ++j) {
    for (int q = 0; q < 3; ++q) w[3 * j + q] = pc.weights(j, q);
    eta[j] = pc.eta(j);
  }
  const auto t = ref::position_consistency_tables(N, pc.neighbours, w, eta);
  Eigen::MatrixXd want_grad;
  const double want = pc.loss(x, &want_grad);
  auto be = make_ref_backend();
  const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> xf = x.cast<float>();
  Tensor tx = be->tensor(std::span<const float>(xf.data(), xf.size())), dist = be->tensor(N), grad = be->tensor(3 * N);
  be->position_consistency({1, uint32_t(N), 1.0f / N},
                           {be->tensor_u32(t.neighbours), be->tensor(t.coef), be->tensor_u32(t.user_offset), be->tensor_u32(t.users)},
                           tx, dist, grad);
  std::vector<float> d(N), gr(3 * N);
  be->read(dist, d);
  be->read(grad, gr);
  double got = 0;
  for (float v : d) got += v;
  got /= N;
  EXPECT_NEAR(got, want, 1e-5 * std::max(1.0, want));
  EXPECT_GT(want, 1e-3);  // x is not a similarity of the reference: L_p is not zero
  for (int j = 0; j < N; ++j)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(gr[3 * j + k], want_grad(j, k), 1e-5) << j << "," << k;
}

TEST(position_consistency, rejects_bad_tables) {
  EXPECT_THROW(ref::position_consistency_tables(3, {{1, 2, 0}, {0, 2, 0}, {0, 1, 1}}, std::vector<double>(9, 0.3),
                                                std::vector<double>(3, 0.0)),
               std::invalid_argument);  // a point is its own neighbour; repeated neighbours
  EXPECT_THROW(ref::position_consistency_tables(2, {{1, 1, 1}}, {0.1, 0.2, 0.3}, {0.0}), std::invalid_argument);  // sizes
  const auto t = random_tables(5, 1);
  for (auto& be : test::both_backends()) {
    Tensor nb = be->tensor_u32(t.neighbours), coef = be->tensor(t.coef), off = be->tensor_u32(t.user_offset),
           users = be->tensor_u32(t.users), x = be->tensor(15), dist = be->tensor(5), grad = be->tensor(15);
    Tensor short_x = be->tensor(14);
    EXPECT_THROW(be->position_consistency({1, 5, 1.0f}, {nb, coef, off, users}, short_x, dist, grad), std::invalid_argument)
        << be->name();
    Tensor coef_big = be->tensor(24), coef_odd = coef_big.slice(1, 20);
    EXPECT_THROW(be->position_consistency({1, 5, 1.0f}, {nb, coef_odd, off, users}, x, dist, grad), std::invalid_argument)
        << be->name();
    be->position_consistency({1, 5, 1.0f}, {nb, coef, off, users}, x, dist, grad);  // well formed: runs
  }
  // The ref backend checks indices (the device trusts them).
  auto ref = make_ref_backend();
  std::vector<uint32_t> bad = t.neighbours;
  bad[4] = 9;
  Tensor nb = ref->tensor_u32(bad), coef = ref->tensor(t.coef), off = ref->tensor_u32(t.user_offset),
         users = ref->tensor_u32(t.users), x = ref->tensor(15), dist = ref->tensor(5), grad = ref->tensor(15);
  EXPECT_THROW(ref->position_consistency({1, 5, 1.0f}, {nb, coef, off, users}, x, dist, grad), std::invalid_argument);
}
