// The minimum-cost assignment against brute force over every matching, on fresh random rectangular matrices
// (with ties, forbidden pairs and empty sides), its min-marginals likewise, and the errors on bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "ratbody/capture/assignment.hpp"
#include "support/files.hpp"

namespace ratbody {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Every injective matching of the rows into the columns, each row matched or not (col -1); visits the
// per-row columns.
void each_matching(int n, int m, const std::function<void(const std::vector<int>&)>& visit) {
  std::vector<int> col(n, -1);
  std::vector<char> used(m, 0);
  std::function<void(int)> rec = [&](int i) {
    if (i == n) return visit(col);
    col[i] = -1;
    rec(i + 1);
    for (int j = 0; j < m; ++j)
      if (!used[j]) {
        used[j] = 1, col[i] = j;
        rec(i + 1);
        used[j] = 0, col[i] = -1;
      }
  };
  rec(0);
}

// Brute-force optimum of the complete form (the smaller side all matched); +inf when none is finite.
double brute_complete(const Eigen::MatrixXd& c) {
  const int n = int(c.rows()), m = int(c.cols()), need = std::min(n, m);
  double best = kInf;
  each_matching(n, m, [&](const std::vector<int>& col) {
    double s = 0;
    int k = 0;
    for (int i = 0; i < n; ++i)
      if (col[i] >= 0) s += c(i, col[i]), ++k;
    if (k == need) best = std::min(best, s);
  });
  return best;
}

// Brute-force optimum of the gated form, optionally with one pair forbidden.
double brute_gated(const Eigen::MatrixXd& c, double gate, int fi = -1, int fj = -1) {
  const int n = int(c.rows()), m = int(c.cols());
  double best = kInf;
  each_matching(n, m, [&](const std::vector<int>& col) {
    double s = 0;
    for (int i = 0; i < n; ++i) {
      if (col[i] < 0) {
        s += gate;
        continue;
      }
      if (c(i, col[i]) > gate || (i == fi && col[i] == fj)) return;
      s += c(i, col[i]);
    }
    best = std::min(best, s);
  });
  return best;
}

// A valid matching: rows and columns agree, no column twice, cost and count as reported.
void expect_consistent(const Eigen::MatrixXd& c, const capture::Assignment& a) {
  ASSERT_EQ(a.col_of_row.size(), size_t(c.rows()));
  ASSERT_EQ(a.row_of_col.size(), size_t(c.cols()));
  double s = 0;
  int k = 0;
  for (int i = 0; i < c.rows(); ++i) {
    const int j = a.col_of_row[i];
    if (j < 0) continue;
    ASSERT_LT(j, c.cols());
    EXPECT_EQ(a.row_of_col[j], i);
    s += c(i, j), ++k;
  }
  for (int j = 0; j < c.cols(); ++j)
    if (a.row_of_col[j] >= 0) {
      EXPECT_EQ(a.col_of_row[a.row_of_col[j]], j);
    }
  EXPECT_EQ(a.matched, k);
  EXPECT_NEAR(a.cost, s, 1e-9);
}

// Random n×m costs; ties: small integers; sometimes forbidden (+inf) pairs.
Eigen::MatrixXd random_costs(std::mt19937_64& rng, int n, int m, bool ties, double p_inf) {
  std::uniform_real_distribution<double> u(0, 10);
  std::uniform_int_distribution<int> small(0, 3);
  std::bernoulli_distribution forbid(p_inf);
  Eigen::MatrixXd c(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) c(i, j) = forbid(rng) ? kInf : ties ? double(small(rng)) : u(rng);
  return c;
}

uint64_t fresh_seed() {
  const uint64_t s = (uint64_t(std::random_device{}()) << 32) ^ std::random_device{}();
  std::printf("seed %llu\n", static_cast<unsigned long long>(s));
  return s;
}

TEST(CaptureAssignment, complete_form_equals_brute_force_on_random_rectangles) {
  const uint64_t seed = fresh_seed();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> size(0, 6);
  int checked = 0, infeasible = 0;
  for (int t = 0; t < 600; ++t) {
    const int n = size(rng), m = size(rng);
    const bool ties = t % 3 == 0;
    const Eigen::MatrixXd c = random_costs(rng, n, m, ties, t % 4 == 0 ? 0.3 : 0.0);
    const double best = brute_complete(c);
    if (best == kInf) {
      ++infeasible;
      EXPECT_NE(test::error_of([&] { capture::min_cost_assignment(c); }).find("finite cost"), std::string::npos);
      continue;
    }
    const auto a = capture::min_cost_assignment(c);
    expect_consistent(c, a);
    EXPECT_EQ(a.matched, std::min(n, m)) << n << "x" << m;
    EXPECT_NEAR(a.cost, best, 1e-9) << n << "x" << m << "\n" << c;
    ++checked;
  }
  EXPECT_GT(checked, 400);
  // Random forbidden pairs make a matrix with no complete matching in most runs, not in all (seed
  // 6285549608935054781 made none in 600 draws): the infeasible case is also checked on matrices that have it
  // by construction, so the test never depends on the draw to cover it.
  std::printf("%d of 600 random matrices had no complete matching\n", infeasible);
  Eigen::MatrixXd row_forbidden(2, 3), column_short(3, 2);
  row_forbidden << kInf, kInf, kInf, 1, 2, 3;          // the first point can go nowhere
  column_short << 1, kInf, 2, kInf, 3, kInf;           // only one column takes anyone, two are needed
  for (const Eigen::MatrixXd& c : {row_forbidden, column_short}) {
    ASSERT_EQ(brute_complete(c), kInf) << c;
    EXPECT_NE(test::error_of([&] { capture::min_cost_assignment(c); }).find("finite cost"), std::string::npos) << c;
  }
}

TEST(CaptureAssignment, gated_form_equals_brute_force_and_never_matches_above_the_gate) {
  const uint64_t seed = fresh_seed();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> size(0, 6);
  std::uniform_real_distribution<double> gates(0, 12);
  for (int t = 0; t < 600; ++t) {
    const int n = size(rng), m = size(rng);
    const bool ties = t % 3 == 0;
    const Eigen::MatrixXd c = random_costs(rng, n, m, ties, t % 4 == 0 ? 0.2 : 0.0);
    const double gate = ties ? double(t % 5) : gates(rng);  // integer gates meet integer costs: ties at the gate
    const auto a = capture::gated_assignment(c, gate);
    expect_consistent(c, a);
    for (int i = 0; i < n; ++i)
      if (a.col_of_row[i] >= 0) {
        EXPECT_LE(c(i, a.col_of_row[i]), gate);
      }
    EXPECT_NEAR(capture::gated_objective(a, gate), brute_gated(c, gate), 1e-9) << n << "x" << m << " gate " << gate << "\n" << c;
  }
}

TEST(CaptureAssignment, min_marginals_equal_brute_force_with_the_pair_forbidden) {
  const uint64_t seed = fresh_seed();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> size(0, 5);
  for (int t = 0; t < 300; ++t) {
    const int n = size(rng), m = size(rng);
    const Eigen::MatrixXd c = random_costs(rng, n, m, t % 3 == 0, 0.0);
    const double gate = 6;
    const auto a = capture::gated_assignment(c, gate);
    const auto margin = capture::gated_margins(c, gate, a);
    ASSERT_EQ(margin.size(), size_t(n));
    const double best = capture::gated_objective(a, gate);
    for (int i = 0; i < n; ++i) {
      if (a.col_of_row[i] < 0) {
        EXPECT_EQ(margin[i], 0.0);
        continue;
      }
      EXPECT_NEAR(margin[i], brute_gated(c, gate, i, a.col_of_row[i]) - best, 1e-9) << i << "\n" << c;
      EXPECT_LE(margin[i], gate - c(i, a.col_of_row[i]) + 1e-9) << "leaving the row unmatched is one alternative";
    }
  }
}

TEST(CaptureAssignment, known_cases_ties_and_empty_sides) {
  // The greedy choice (row 0 takes its cheapest column 0) is not the optimum.
  Eigen::MatrixXd c(2, 2);
  c << 1, 2, 2, 10;
  auto a = capture::min_cost_assignment(c);
  EXPECT_EQ(a.col_of_row, (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(a.cost, 4);
  // All equal: any complete matching, cost 3 rows × 5.
  a = capture::min_cost_assignment(Eigen::MatrixXd::Constant(3, 4, 5.0));
  EXPECT_EQ(a.matched, 3);
  EXPECT_DOUBLE_EQ(a.cost, 15);
  // More rows than columns: every column matched.
  a = capture::min_cost_assignment(Eigen::MatrixXd::Constant(4, 2, 1.0));
  EXPECT_EQ(a.matched, 2);
  EXPECT_EQ(std::count(a.col_of_row.begin(), a.col_of_row.end(), -1), 2);
  // Empty sides.
  for (auto [n, m] : {std::pair{0, 0}, std::pair{0, 3}, std::pair{3, 0}}) {
    const Eigen::MatrixXd e(n, m);
    a = capture::min_cost_assignment(e);
    EXPECT_EQ(a.matched, 0);
    EXPECT_EQ(a.col_of_row, std::vector<int>(n, -1));
    EXPECT_EQ(a.row_of_col, std::vector<int>(m, -1));
    a = capture::gated_assignment(e, 8);
    EXPECT_EQ(a.matched, 0);
    EXPECT_DOUBLE_EQ(capture::gated_objective(a, 8), 8.0 * n);
  }
  // The gate: one pair of 7 beside one of 1 is worse than leaving a row out at 8 when the 1 must yield.
  Eigen::MatrixXd g(2, 2);
  g << 1, 7, 7, kInf;
  a = capture::gated_assignment(g, 8);
  EXPECT_EQ(a.col_of_row, (std::vector<int>{0, -1}));
  a = capture::gated_assignment(g, 0.5);
  EXPECT_EQ(a.matched, 0);
}

TEST(CaptureAssignment, nan_negative_and_bad_gates_are_errors_naming_the_entry) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Ones(2, 3);
  c(1, 2) = std::nan("");
  EXPECT_NE(test::error_of([&] { capture::min_cost_assignment(c); }).find("cost(1, 2) is NaN"), std::string::npos);
  EXPECT_NE(test::error_of([&] { capture::gated_assignment(c, 8); }).find("cost(1, 2) is NaN"), std::string::npos);
  c(1, 2) = 1;
  c(0, 1) = -0.5;
  EXPECT_NE(test::error_of([&] { capture::min_cost_assignment(c); }).find("cost(0, 1)"), std::string::npos);
  EXPECT_NE(test::error_of([&] { capture::gated_assignment(c, 8); }).find("negative"), std::string::npos);
  c(0, 1) = 1;
  for (double gate : {-1.0, kInf, std::nan("")})
    EXPECT_NE(test::error_of([&] { capture::gated_assignment(c, gate); }).find("gate"), std::string::npos) << gate;
  const auto a = capture::gated_assignment(c, 8);
  EXPECT_NE(test::error_of([&] { capture::gated_margins(Eigen::MatrixXd::Ones(3, 3), 8, a); }).find("another matrix"),
            std::string::npos);
}

}  // namespace
}  // namespace ratbody
