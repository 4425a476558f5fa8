// Leaving out the keypoints no frame observes (include/ratbody/model/observed_keypoints.hpp).
#include "ratbody/model/observed_keypoints.hpp"

#include <set>

#include "ratbody/error.hpp"

namespace ratbody::model {

std::vector<std::string> drop_unobserved_keypoints(data::Dataset& d) {
  std::set<std::string> seen;
  for (const auto& k : d.keypoints) seen.insert(k.keypoint);
  std::vector<std::string> kept, dropped;
  for (const auto& n : d.keypoint_names) (seen.count(n) ? kept : dropped).push_back(n);
  if (kept.size() < 3) {
    std::string have;
    for (const auto& n : kept) have += (have.empty() ? "" : ", ") + n;
    throw InputError("dataset.json: keypoints: keypoints.csv observes only " + std::to_string(kept.size()) + " of them (" +
                     (have.empty() ? std::string("none") : have) + "); the model needs at least 3");
  }
  d.keypoint_names = kept;
  return dropped;
}

}  // namespace ratbody::model
