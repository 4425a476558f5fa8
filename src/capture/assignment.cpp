// Minimum-cost rectangular assignment by shortest augmenting paths (include/ratbody/capture/assignment.hpp).
// Own code: none of the project's dependencies (Eigen, OpenCV, CHOLMOD) has one, and Debian packages no small
// maintained C++ library for it (dlib's takes integer costs and would be a large new dependency).
//
// Rows are added one at a time. Row potentials u and column potentials v keep every reduced cost
// c_ij − u_i − v_j ≥ 0 and the matched pairs' at 0. Adding row r is a Dijkstra search over the columns on the
// reduced costs (a matched column leads on to its row at no cost) until a free column is reached at distance
// D; the potentials move by the distances (capped at D) so that the path's pairs become tight, and the
// matching is flipped along the path. Each search costs O(n m); n searches.
#include "ratbody/capture/assignment.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "ratbody/error.hpp"

namespace ratbody::capture {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void check_costs(const Eigen::MatrixXd& c) {
  for (Eigen::Index i = 0; i < c.rows(); ++i)
    for (Eigen::Index j = 0; j < c.cols(); ++j) {
      const double x = c(i, j);
      const std::string where = "assignment: cost(" + std::to_string(i) + ", " + std::to_string(j) + ")";
      if (std::isnan(x)) throw InputError(where + " is NaN");
      if (x < 0) throw InputError(where + " = " + std::to_string(x) + " is negative (costs must be >= 0)");
    }
}

// n ≤ m; c(i, j) ≥ 0 or +∞. Returns the column of every row; false when some row cannot be matched.
template <class Cost>
bool solve(int n, int m, const Cost& c, std::vector<int>& col_of_row) {
  std::vector<double> u(n, 0.0), v(m, 0.0), dist(m);
  std::vector<int> row_of_col(m, -1), pred(m), done_cols;
  std::vector<char> done(m);
  col_of_row.assign(n, -1);
  for (int r = 0; r < n; ++r) {
    std::fill(dist.begin(), dist.end(), kInf);
    std::fill(done.begin(), done.end(), 0);
    done_cols.clear();
    int i = r, free_col = -1;
    double base = 0;  // distance of row i from r
    for (;;) {
      for (int j = 0; j < m; ++j) {
        if (done[j]) continue;
        const double cij = c(i, j);
        if (cij == kInf) continue;
        const double d = base + cij - u[i] - v[j];
        if (d < dist[j]) dist[j] = d, pred[j] = i;
      }
      int best = -1;
      for (int j = 0; j < m; ++j)
        if (!done[j] && (best < 0 || dist[j] < dist[best])) best = j;
      if (best < 0 || dist[best] == kInf) return false;
      done[best] = 1;
      done_cols.push_back(best);
      if (row_of_col[best] < 0) {
        free_col = best;
        break;
      }
      i = row_of_col[best];
      base = dist[best];
    }
    const double D = dist[free_col];
    u[r] += D;
    for (int j : done_cols) {
      if (j == free_col) continue;
      const double shift = D - dist[j];  // ≥ 0: j was settled before the free column
      v[j] -= shift;
      u[row_of_col[j]] += shift;
    }
    // Flip the matching along the path back to r.
    for (int j = free_col;;) {
      const int row = pred[j], next = col_of_row[row];
      row_of_col[j] = row;
      col_of_row[row] = j;
      if (row == r) break;
      j = next;
    }
  }
  return true;
}

Assignment finish(const Eigen::MatrixXd& cost, std::vector<int> col_of_row) {
  Assignment a;
  a.col_of_row = std::move(col_of_row);
  a.row_of_col.assign(cost.cols(), -1);
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    const int j = a.col_of_row[i];
    if (j < 0) continue;
    a.row_of_col[j] = static_cast<int>(i);
    a.cost += cost(i, j);
    ++a.matched;
  }
  return a;
}

Assignment gated(const Eigen::MatrixXd& cost, double gate, int forbid_row = -1, int forbid_col = -1) {
  const int n = static_cast<int>(cost.rows()), m = static_cast<int>(cost.cols());
  // Columns m .. m+n-1: row i's own "unmatched" column at cost gate.
  auto c = [&](int i, int j) -> double {
    if (j >= m) return j - m == i ? gate : kInf;
    if (i == forbid_row && j == forbid_col) return kInf;
    const double x = cost(i, j);
    return x <= gate ? x : kInf;
  };
  std::vector<int> col;
  if (!solve(n, m + n, c, col)) throw std::logic_error("gated assignment: no solution (cannot happen)");
  for (int& j : col)
    if (j >= m) j = -1;
  return finish(cost, std::move(col));
}

}  // namespace

Assignment min_cost_assignment(const Eigen::MatrixXd& cost) {
  check_costs(cost);
  const int n = static_cast<int>(cost.rows()), m = static_cast<int>(cost.cols());
  std::vector<int> col;
  if (n <= m) {
    if (!solve(n, m, [&](int i, int j) { return cost(i, j); }, col))
      throw InputError("assignment: no matching of all " + std::to_string(n) + " rows has a finite cost");
    return finish(cost, std::move(col));
  }
  std::vector<int> row_of_col;
  if (!solve(m, n, [&](int j, int i) { return cost(i, j); }, row_of_col))
    throw InputError("assignment: no matching of all " + std::to_string(m) + " columns has a finite cost");
  col.assign(n, -1);
  for (int j = 0; j < m; ++j) col[row_of_col[j]] = j;
  return finish(cost, std::move(col));
}

Assignment gated_assignment(const Eigen::MatrixXd& cost, double gate) {
  if (!std::isfinite(gate) || gate < 0) throw InputError("assignment: the gate must be finite and >= 0, got " + std::to_string(gate));
  check_costs(cost);
  return gated(cost, gate);
}

double gated_objective(const Assignment& a, double gate) {
  return a.cost + gate * static_cast<double>(a.col_of_row.size() - static_cast<size_t>(a.matched));
}

std::vector<double> gated_margins(const Eigen::MatrixXd& cost, double gate, const Assignment& a) {
  if (!std::isfinite(gate) || gate < 0) throw InputError("assignment: the gate must be finite and >= 0, got " + std::to_string(gate));
  check_costs(cost);
  if (a.col_of_row.size() != static_cast<size_t>(cost.rows()))
    throw InputError("assignment: margins of an assignment of another matrix");
  const double best = gated_objective(a, gate);
  std::vector<double> margin(a.col_of_row.size(), 0.0);
  for (size_t i = 0; i < margin.size(); ++i) {
    const int j = a.col_of_row[i];
    if (j < 0) continue;
    const Assignment alt = gated(cost, gate, static_cast<int>(i), j);
    margin[i] = std::max(0.0, gated_objective(alt, gate) - best);
  }
  return margin;
}

}  // namespace ratbody::capture
