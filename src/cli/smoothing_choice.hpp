// The --smooth-keypoints option of the commands that read keypoints (predict, eval): off, auto (σ per keypoint
// by leave-one-out cross-validation on the file's own tracks) or a σ in frames for every keypoint.
#pragma once
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "ratbody/model/keypoint_smoothing.hpp"

namespace ratbody::cli {

inline void add_smoothing_option(Args& a) {
  a.option("smooth-keypoints", "off",
           "smooth each keypoint's track in time before predicting: off | auto (Gaussian σ per keypoint by leave-one-out "
           "cross-validation; assumes the jitter is independent from frame to frame) | SIGMA (frames, for every keypoint)");
}

// What --smooth-keypoints asked for, read before any file is (BadInput on a value that is none of the three).
struct SmoothingRequest {
  bool on = false, automatic = false;
  double sigma_frames = 0;  // when on and not automatic
};

inline SmoothingRequest smoothing_request(const Args& a, const std::string& command) {
  const std::string v = a.str("smooth-keypoints");
  if (v == "off") return {};
  if (v == "auto") return {true, true, 0};
  double sigma = -1;
  try {
    size_t used = 0;
    sigma = std::stod(v, &used);
    if (used != v.size()) sigma = -1;
  } catch (const std::exception&) {
  }
  if (!(std::isfinite(sigma) && sigma >= 0 && sigma <= 1000))
    throw BadInput(command + ": --smooth-keypoints must be off, auto or a sigma in [0, 1000] frames, got '" + v + "'");
  return {true, false, sigma};
}

// Smooths `frames` as asked and prints the σ each keypoint got.
inline void smooth_as_asked(const SmoothingRequest& r, const std::string& command, const std::vector<std::string>& keypoint_names,
                            std::vector<model::Frame>& frames) {
  if (!r.on) return;
  model::KeypointSmoothing s{std::vector<double>(keypoint_names.size(), r.sigma_frames), 2};
  if (r.automatic) s = model::choose_keypoint_smoothing(frames, s.degree).smoothing;
  model::smooth_keypoints(frames, s);
  std::printf("%s: keypoints smoothed in time (local parabola; Gaussian sigma in frames%s):", command.c_str(),
              r.automatic ? ", by cross-validation" : "");
  for (size_t k = 0; k < keypoint_names.size(); ++k) std::printf(" %s %.1f", keypoint_names[k].c_str(), s.sigma_frames[k]);
  std::printf("\n");
}

}  // namespace ratbody::cli
