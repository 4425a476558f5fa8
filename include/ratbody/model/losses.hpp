// The per-frame losses of training (model units unless said): L_3D on the markers a frame's rat has, L_p on
// every predicted point (position_consistency.hpp), L_s on the silhouettes (silhouette_loss.hpp).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/model/ratbodyformer.hpp"
#include "ratbody/model/silhouette_loss.hpp"

namespace ratbody::model {

// L_3D = mean over the frame's target_mask of ‖x_j − target_j‖ (0 with no targets); grad (N×3) overwritten.
double marker_loss(const PreparedFrame& frame, const Eigen::MatrixXd& x, Eigen::MatrixXd* grad = nullptr);

// The views of one frame whose masks the dataset has (empty when it has none): DIR/masks/SESSION/CAMERA/FRAME.png.
std::vector<SilhouetteView> frame_silhouettes(const std::string& dataset_dir, const data::Calibration& calibration,
                                              const std::string& session, int frame);

}  // namespace ratbody::model
