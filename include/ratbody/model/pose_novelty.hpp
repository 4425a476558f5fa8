// How far a frame's pose is from the poses a model was trained on (issue 20: the network's correction is right on
// poses like its training frames and wrong on new ones; issue 19: a frame far outside what the model met is flagged).
//
// A frame's pose is its keypoints in the body frame (ridge_baseline.hpp: origin at the tail base, x along the floor
// projection of tail base → nose, z up), so a rat walking anywhere in the arena, in any heading, has the same pose.
// The distance between two frames is the RMS, over the keypoints both observe (the tail base, always at the origin,
// left out), of their body-frame distance in mm; a frame's novelty is its distance to the nearest reference frame
// (at most `max_reference` training frames, evenly spaced in the given order). Fewer than three keypoints in common
// with a reference frame: that reference frame is not compared. No body frame, or no comparable reference frame:
// no novelty (nullopt).
//
// Millimetres keep the figure readable ("12 mm from any training pose"); a larger rat's poses are further apart, so
// the threshold that calls a frame novel is not a constant but the distribution of novelty over frames the model was
// validated on (see Thresholds).
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "ratbody/model/frames.hpp"
#include "ratbody/model/ridge_baseline.hpp"

namespace ratbody::model {

class PoseNovelty {
 public:
  PoseNovelty() = default;
  // InputError when the keypoints have no tail base or head (BodyFrameRoles) or no frame has a body frame.
  static PoseNovelty fit(const std::vector<std::string>& keypoint_names, const std::vector<Frame>& reference,
                         int max_reference = 4000);

  std::optional<double> novelty_mm(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed) const;
  std::vector<std::optional<double>> novelty_mm(const std::vector<Frame>& frames) const;

  int reference_frames() const { return static_cast<int>(poses_.size()); }
  bool empty() const { return poses_.empty(); }
  const std::vector<std::string>& keypoint_names() const { return names_; }

  // The stored form (checkpoint): the reference poses, M × K × 3 body-frame mm (0 where a keypoint is missing), and
  // M × K observed flags (1 or 0): every value finite, so a checkpoint's tensors are finite numbers throughout.
  struct Stored {
    std::vector<float> poses, observed;
  };
  Stored stored() const;
  // InputError when the sizes are not M × K × 3 and M × K, a flag is not 0 or 1, or an observed value not finite.
  static PoseNovelty from_stored(std::vector<std::string> keypoint_names, const Stored& stored);

 private:
  std::vector<std::string> names_;
  BodyFrameRoles roles_;
  std::vector<Eigen::MatrixXf> poses_;  // per reference frame K×3, NaN rows where missing
};

// The q-quantile (linear interpolation, q in [0, 1]) of the values present; nullopt when none is.
std::optional<double> quantile_of(const std::vector<std::optional<double>>& values, double q);

}  // namespace ratbody::model
