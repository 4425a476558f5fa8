// Temporal smoothing of keypoint tracks: a pose estimator's errors jitter from frame to frame while a rat moves
// smoothly at video rates, so a local fit in time removes much of the jitter at the cost of a small bias where
// the rat accelerates.
//
// Each (session, individual)'s track of each keypoint is fitted, at every frame where the keypoint is observed,
// by a polynomial in time (degree 0, 1 or 2) weighted by a Gaussian of the frame distance (σ in frames,
// frames up to 3σ away), over that keypoint's observed frames only. A missing keypoint stays missing: nothing is
// invented, and frames are matched by their frame numbers, so a gap in the track is a gap in time.
//
// σ can be chosen from the data alone, per keypoint, by leave-one-out cross-validation: the smoother is linear,
// so the error of predicting a point from its neighbours alone is its residual / (1 − its own weight). This
// assumes the jitter is independent from frame to frame; jitter correlated in time would be taken for motion.
#pragma once
#include <vector>

#include "ratbody/model/frames.hpp"

namespace ratbody::model {

struct KeypointSmoothing {
  std::vector<double> sigma_frames;  // one per keypoint; 0: that keypoint is not smoothed
  int degree = 2;                    // local polynomial: 0 (weighted mean), 1 (line), 2 (parabola: keeps accelerations)
};

// Smooths the observed keypoints of `frames` in place. Throws std::invalid_argument on a σ that is negative or
// not finite, as many σ as keypoints not given, a degree outside [0, 2], or a frame number repeated within one
// (session, individual). The frames may come in any order.
void smooth_keypoints(std::vector<Frame>& frames, const KeypointSmoothing& s);

// Per keypoint, the σ of `grid` with the least leave-one-out error, and that error (RMS over the keypoint's
// observed points, mm); a keypoint whose every track is too short to cross-validate gets 0. The grid is in
// steps of the tracks (each > 0): σ = grid value × the median frame-number step between consecutive frames, so a
// file holding every 10th frame of its video is smoothed over as many of its own frames as one holding all.
struct SmoothingChoice {
  KeypointSmoothing smoothing;
  std::vector<double> cv_rms_mm;
};
SmoothingChoice choose_keypoint_smoothing(const std::vector<Frame>& frames, int degree = 2,
                                          const std::vector<double>& grid = {0.5, 1, 1.5, 2, 3, 4, 6, 8, 12});

}  // namespace ratbody::model
