#include "kernels_ref/position_consistency.hpp"

#include <stdexcept>
#include <string>

namespace ratbody::ref {

PositionConsistencyTables position_consistency_tables(uint32_t n, const std::vector<std::array<int, 3>>& neighbours,
                                                      const std::vector<double>& weights, const std::vector<double>& eta) {
  if (neighbours.size() != n || weights.size() != 3 * size_t(n) || eta.size() != n)
    throw std::invalid_argument("position_consistency_tables: expected " + std::to_string(n) + " neighbour triples, " +
                                std::to_string(3 * n) + " weights and " + std::to_string(n) + " offsets");
  PositionConsistencyTables t;
  t.n = n;
  std::vector<std::vector<uint32_t>> users(n);
  for (uint32_t j = 0; j < n; ++j) {
    const auto& nb = neighbours[j];
    if (nb[0] == nb[1] || nb[0] == nb[2] || nb[1] == nb[2])
      throw std::invalid_argument("position_consistency_tables: point " + std::to_string(j) + " has a repeated neighbour");
    users[j].push_back(4 * j);
    for (int q = 0; q < 3; ++q) {
      const int k = neighbours[j][q];
      if (k < 0 || uint32_t(k) >= n || uint32_t(k) == j)
        throw std::invalid_argument("position_consistency_tables: point " + std::to_string(j) + " has a bad neighbour " +
                                    std::to_string(k));
      t.neighbours.push_back(uint32_t(k));
      users[k].push_back(4 * j + 1 + q);
      t.coef.push_back(float(weights[3 * j + q]));
    }
    t.coef.push_back(float(eta[j]));
  }
  t.user_offset.push_back(0);
  for (uint32_t i = 0; i < n; ++i) {
    // users[i] is ascending: j runs upwards, and i's own term (4 i) enters when j = i.
    t.users.insert(t.users.end(), users[i].begin(), users[i].end());
    t.user_offset.push_back(uint32_t(t.users.size()));
  }
  return t;
}

}  // namespace ratbody::ref
