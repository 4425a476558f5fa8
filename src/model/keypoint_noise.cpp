// Gaussian keypoint noise (include/ratbody/model/keypoint_noise.hpp).
#include "ratbody/model/keypoint_noise.hpp"

namespace ratbody::model {

void add_keypoint_noise(Frame& f, std::normal_distribution<double>& noise, std::mt19937_64& rng) {
  for (Eigen::Index k = 0; k < f.keypoints.rows(); ++k)
    if (f.observed[static_cast<size_t>(k)])
      for (int c = 0; c < 3; ++c) f.keypoints(k, c) += noise(rng);
}

}  // namespace ratbody::model
