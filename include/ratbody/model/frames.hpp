// A dataset's frames as the model reads them: per (session, frame, individual), the K keypoints with their
// observed flags and the labelled markers (manual or semi_auto rows), in mm in the world frame.
#pragma once
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "ratbody/data/dataset.hpp"

namespace ratbody::model {

struct Frame {
  std::string session, individual;
  int frame = 0;
  Eigen::MatrixXd keypoints;                     // K×3 (rows of missing keypoints are 0)
  std::vector<bool> observed;                    // K
  std::map<std::string, Eigen::Vector3d> markers;  // labelled markers of this frame by id
  int observed_count() const;
};

// Every (session, frame, individual) that has keypoint rows, ordered by session, individual, frame.
std::vector<Frame> dataset_frames(const data::Dataset& d);

// The frames inside a list of ranges (a split's train, val or test), in the order of `frames`.
// labelled_only: keep only frames with at least one labelled marker.
std::vector<Frame> frames_in(const std::vector<Frame>& frames, const std::vector<data::FrameRange>& ranges,
                             bool labelled_only);

}  // namespace ratbody::model
