// The options of `ratbody predict` that `ratbody overlay` shares when it predicts first, declared once so that the
// two commands read a keypoint file and predict it the same way: how to read the file (format, map, units, up axis,
// frames, scores, track, session, individual) and how to predict it (floor, a new rat's points, keypoint smoothing).
// PredictSettings comes from them by one function.
#pragma once
#include "cli/args.hpp"
#include "cli/model_options.hpp"
#include "cli/predict_session.hpp"

namespace ratbody::cli {

// --format, --map, --units, --up, --frames, --min-score, --track, --session, --individual.
void add_keypoint_reading_options(Args& a);
// --floor, --new-rat-per-point (old name --new-rat-guises), --smooth-keypoints.
void add_prediction_options(Args& a);

// Every field of PredictSettings from those options (BadInput naming the option on a bad value; the map file is
// read), the models' record and `meshes`, and the request that surface.json records. `a` must also hold --backend.
PredictSettings predict_settings_from(const Args& a, const ModelChoice& models, bool meshes);

}  // namespace ratbody::cli
