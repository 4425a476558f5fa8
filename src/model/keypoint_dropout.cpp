// Keypoint dropout (include/ratbody/model/keypoint_dropout.hpp).
#include "ratbody/model/keypoint_dropout.hpp"

#include <algorithm>

#include "ratbody/error.hpp"

namespace ratbody::model {

int drop_keypoints(Frame& f, double p, int keep, std::mt19937_64& rng) {
  if (!(p >= 0 && p <= 1) || keep < 0) throw InputError("keypoint dropout: p must be in [0, 1] and keep >= 0");
  int observed = static_cast<int>(std::count(f.observed.begin(), f.observed.end(), true));
  std::uniform_real_distribution<double> u(0, 1);
  int dropped = 0;
  for (size_t k = 0; k < f.observed.size(); ++k) {
    if (!f.observed[k]) continue;
    const bool drop = u(rng) < p;  // drawn for every observed keypoint, so the stream does not depend on `keep`
    if (!drop || observed <= keep) continue;
    f.observed[k] = false;
    f.keypoints.row(static_cast<Eigen::Index>(k)).setZero();
    --observed, ++dropped;
  }
  return dropped;
}

}  // namespace ratbody::model
