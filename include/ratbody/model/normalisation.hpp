// The model frame (DESIGN.md, "Normalisation"): every frame is turned about gravity (+z) so the rat's face
// looks along +x, centred, and scaled so the canonical surface lies in [-1, 1]:
//
//   x_model = R_z(−θ) (x_world − o) / s + q
//
// θ the frame's heading (from its keypoints), o the centroid of the frame's observed keypoints, q the
// centroid of the same keypoints' canonical places p̃ (so a rat in the canonical pose lands on S̃), s the
// model's length unit in mm (one per model: half the canonical surface's largest extent).
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace ratbody::model {

struct FrameTransform {
  double theta = 0;  // heading, radians, about +z
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();   // o, mm
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();   // q, model units
  double scale = 1;  // s, mm per model unit
  Eigen::MatrixXd to_model(const Eigen::MatrixXd& world) const;  // k×3 → k×3
  Eigen::MatrixXd to_world(const Eigen::MatrixXd& model) const;
};

// Which keypoints give the heading: forward = (head − rear) in the xy plane plus the left−right axis turned
// by −90° (so a rearing rat, whose body axis is vertical, still has a heading from its ears and hind paws).
struct HeadingRoles {
  std::vector<int> head, rear;               // averaged when observed (nose; eyes; ears)
  std::vector<std::pair<int, int>> lateral;  // (left, right) pairs: ears, hind paws
};
// The roles for the standard keypoint names (nose, eye_*, ear_*, paw_*_*, tail_base); InputError naming
// what is missing when the names cannot give a heading.
HeadingRoles heading_roles(const std::vector<std::string>& keypoint_names);

// Heading angle θ of one frame (keypoints K×3, observed K flags); nullopt when neither a head–rear pair nor
// a left–right pair is observed or both are vertical.
std::optional<double> heading(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed,
                              const HeadingRoles& roles);

// The transform of one frame. canonical_keypoints: p̃ in model units (K×3). nullopt as for heading().
std::optional<FrameTransform> frame_transform(const Eigen::MatrixXd& keypoints, const std::vector<bool>& observed,
                                              const HeadingRoles& roles, const Eigen::MatrixXd& canonical_keypoints,
                                              double scale);

}  // namespace ratbody::model
