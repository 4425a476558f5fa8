// Semi-automatic annotation (DESIGN.md; docs/annotation.md): a model trained on the manually labelled frames
// predicts the markers of the unlabelled frames, and each frame's anonymous triangulated beads are matched to
// the predictions of that rat's markers by a minimum-cost assignment (capture/assignment.hpp); matched beads
// get the marker's id and the label semi_auto, and training reads them as labels like the manual ones.
//
// Per frame: rows = the frame's unlabelled beads, columns = the rat's markers in the model that are not
// already labelled in that frame, cost = distance in mm between bead and prediction. The gated assignment
// leaves a bead unmatched rather than pair it farther than the gate. A match is then kept only when its
// min-marginal (how much worse the best labelling of the frame without that pair is, in mm of summed
// distance; capture::gated_margins) is at least `margin_mm`: a pair that a nearly-as-good alternative
// labelling contradicts is a guess, and a wrong label costs more in training than a missing one.
#pragma once
#include <Eigen/Core>
#include <map>
#include <string>
#include <tuple>

#include "ratbody/model/ratbodyformer.hpp"
#include "ratbody/data/dataset.hpp"

namespace ratbody::capture {

struct SemiAutoOptions {
  double gate_mm = 8;    // a bead is never given a marker whose prediction is farther than this
  double margin_mm = 2;  // matches whose min-marginal is below this stay unlabelled (0: keep every match)
  int chunk = 64;        // frames per prediction batch
};

struct SemiAutoReport {
  int frames = 0;             // frames with unlabelled beads of a known rat in the ranges, predicted
  int frames_unpredicted = 0;  // such frames without keypoint rows or with too few keypoints for a heading
  int frames_unknown_rat = 0;  // frames in the ranges with unlabelled beads of rats the model does not know
  long beads = 0;             // unlabelled beads of the predicted frames
  long labelled = 0;          // of them, given an id (semi_auto)
  long beyond_gate = 0;       // left: no marker within the gate (or its markers went to nearer beads)
  long ambiguous = 0;         // left: matched, but with a min-marginal below margin_mm
  long left_elsewhere = 0;    // unlabelled rows not considered (outside the ranges, unknown rats, unpredicted)
  double mean_match_mm = 0;   // mean distance of the labelled beads to their predictions
};

// The dataset with the semi-automatic labels: the same rows in the same order, where only unlabelled rows of
// frames in `split`'s train_semi_auto ranges may change (marker id set, label semi_auto); manual and existing
// semi_auto rows are kept as they are. InputError when the split is missing, has no train_semi_auto ranges,
// or the dataset's keypoints differ from the model's. = label_from_predictions(predict_unlabelled(...)).
data::Dataset annotate_semi_auto(model::RatBodyFormer& model, const data::Dataset& data, const std::string& split,
                                const SemiAutoOptions& options = {}, SemiAutoReport* report = nullptr);

// The two steps. Predicted marker positions (world mm) per (session, individual, frame), by marker id.
using MarkerPredictions = std::map<std::tuple<std::string, std::string, int>, std::map<std::string, Eigen::Vector3d>>;

// The model's predictions of the rat's own markers for every frame of the split's train_semi_auto ranges with
// unlabelled rows of a rat the model has markers of; report (if given) receives frames_unknown_rat and
// frames_unpredicted.
MarkerPredictions predict_unlabelled(model::RatBodyFormer& model, const data::Dataset& data, const std::string& split,
                                     int chunk = 64, SemiAutoReport* report = nullptr);

// Labels the unlabelled beads of the range frames that have predictions (any predictor's), as above; the
// unlabelled rows of other frames are counted in left_elsewhere.
data::Dataset label_from_predictions(const data::Dataset& data, const std::string& split, const MarkerPredictions& predictions,
                                    const SemiAutoOptions& options = {}, SemiAutoReport* report = nullptr);

}  // namespace ratbody::capture
