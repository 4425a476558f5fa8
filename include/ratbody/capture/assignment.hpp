// Minimum-cost rectangular assignment (the Hungarian method, as shortest augmenting paths with potentials in
// the manner of Jonker and Volgenant): O(n² m) for n ≤ m, the smaller side matched completely.
//
//   min  Σ_(i,j) matched c_ij      over matchings that pair every row (n ≤ m) or every column (n > m)
//
// The gated form, for matching observations to predictions where some have no partner:
//
//   min  Σ_(i,j) matched c_ij + g · (rows left unmatched),  pairs with c_ij > g never matched,
//
// which is the same as max Σ matched (g − c_ij): each pair gains what it is below the gate g, so the answer is
// symmetric in rows and columns, and a pair at exactly g gains nothing (it may or may not be matched).
//
// Costs must be ≥ 0 (the potentials start at 0) and not NaN; +∞ marks a pair that may not be matched. Bad
// input is an InputError naming the entry.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace ratbody::capture {

struct Assignment {
  std::vector<int> col_of_row;  // rows: the matched column, or -1
  std::vector<int> row_of_col;  // cols: the matched row, or -1
  double cost = 0;              // Σ c_ij over the matched pairs
  int matched = 0;              // number of matched pairs
};

// Every row (n ≤ m) or every column (n > m) matched at the least total cost; an empty side gives an empty
// matching. InputError when no such matching has a finite cost (a row or column with only +∞ pairs, ...).
Assignment min_cost_assignment(const Eigen::MatrixXd& cost);

// The gated form above; gate finite and ≥ 0. Always has a solution (everything unmatched is one).
Assignment gated_assignment(const Eigen::MatrixXd& cost, double gate);

// The objective of the gated form for an assignment: Σ matched c_ij + gate · (rows left unmatched).
double gated_objective(const Assignment& a, double gate);

// For each row matched in `a` (an optimum of gated_assignment(cost, gate)), its min-marginal: how much the
// gated objective rises when that one pair is forbidden and everything else is matched again as well as it
// can be. 0 for unmatched rows. A small margin says another labelling of the whole set is nearly as good.
std::vector<double> gated_margins(const Eigen::MatrixXd& cost, double gate, const Assignment& a);

}  // namespace ratbody::capture
