#include "ratbody/model/new_rat.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace ratbody::model {

std::vector<Guise> new_rat_guises(const CanonicalModel& cm, const std::string& individual, double size,
                                  const std::vector<RatParams>& met) {
  if (!(size > 0 && std::isfinite(size)))
    throw std::invalid_argument("model: rat " + individual + "'s size must be positive and finite");
  std::vector<Guise> guises;
  for (const auto& r : met) {
    if (!(r.size > 0)) continue;
    Guise g;
    g.as = r.individual;
    const auto mine = cm.points_of(r.individual);
    for (int j = 0; j < cm.N(); ++j)
      if (mine[j]) g.points.push_back(j);
    if (g.points.empty()) continue;
    g.params = cm.new_rat_params(individual, size, {r});  // one met rat: its T, its C at this size
    guises.push_back(std::move(g));
  }
  return guises;
}

std::vector<int> points_in_no_guise(int N, const std::vector<Guise>& guises) {
  std::vector<bool> in_guise(N, false);
  for (const auto& g : guises)
    for (int j : g.points) in_guise.at(j) = true;
  std::vector<int> rest;
  for (int j = 0; j < N; ++j)
    if (!in_guise[j]) rest.push_back(j);
  return rest;
}

void predict_in_guises(RatBodyFormer& model, int rat, const std::vector<Guise>& guises, const std::vector<Frame>& raw,
                       const std::vector<PreparedFrame>& prepared, std::vector<Eigen::MatrixXd>& pred, Gating gating) {
  auto& cm = model.canonical();
  if (rat < 0 || rat >= static_cast<int>(cm.rats.size())) throw std::invalid_argument("predict_in_guises: no rat " + std::to_string(rat));
  if (pred.size() != prepared.size()) throw std::invalid_argument("predict_in_guises: one prediction per prepared frame");
  std::vector<Frame> frames;
  for (const auto& f : raw)
    if (cm.rat_index(f.individual) == rat) frames.push_back(f);
  if (frames.empty() || guises.empty()) return;
  using Key = std::tuple<std::string, int>;
  std::map<Key, size_t> index;  // (session, frame) → the prepared frame of this rat
  for (size_t k = 0; k < prepared.size(); ++k)
    if (prepared[k].rat == rat) index[{prepared[k].session, prepared[k].frame}] = k;
  struct Restore {
    RatParams& slot;
    RatParams saved;
    ~Restore() { slot = saved; }
  } restore{cm.rats[rat], cm.rats[rat]};
  for (const auto& g : guises) {
    const RatParams& own = restore.saved;
    if (g.params.c_p == own.c_p && g.params.t_p == own.t_p && g.params.c_b == own.c_b && g.params.t_b == own.t_b)
      continue;  // the rat's own parameters (a model that met one rat): the same prediction
    cm.rats[rat] = g.params;
    cm.rats[rat].individual = restore.saved.individual;
    const auto in_guise = model.prepare(frames);
    const auto x = model.predict_world(in_guise, 64, gating);
    size_t matched = 0;
    for (size_t i = 0; i < in_guise.size(); ++i) {
      const auto it = index.find({in_guise[i].session, in_guise[i].frame});
      if (it == index.end()) continue;  // a raw frame `prepared` was not made from
      ++matched;
      for (int j : g.points) pred[it->second].row(j) = x[i].row(j);
    }
    if (matched != index.size()) throw std::logic_error("predict_in_guises: a prepared frame of the rat was not predicted in its guise");
  }
}

}  // namespace ratbody::model
