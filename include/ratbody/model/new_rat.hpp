// How a rat the model has not met is predicted (docs/model.md, "Inference"), in its met rats' guises.
//
// A new rat starts from the met rats (CanonicalModel::new_rat_params: their mean T and size-relative C at its own
// size). Then every point whose bead one of the met rats carries (its owner; the points are the union of the met
// rats' beads) is predicted again with the owner's own C, T at the new rat's size, "in the owner's guise": training
// teaches the network point j (L_3D) only on frames of j's owner, with the owner's parameters, so those are the
// inputs under which its answer for j was fitted; the met rats' mean is an input on which it was taught no point.
// The new rat's keypoints, size and pose are its own in every guise; only C and T are borrowed.
//
//   auto guises = model::new_rat_guises(cm, rat, start.size, met);
//   auto pred = model.predict_world(prepared);                                 // the start, every point
//   model::predict_in_guises(model, rat_index, guises, raw, prepared, pred);   // owned points, in their guises
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

struct Guise {
  std::string as;           // the met rat whose parameters these are
  RatParams params;         // its C times (the new rat's size / its own), its T; named after the new rat
  std::vector<int> points;  // the points this guise predicts: the beads of `as`
};

// One guise per met rat that owns at least one point and whose size is known (a checkpoint from before sizes were
// kept has none: its rats give no guise, and their points keep the start's prediction). `size`: the new rat's
// (positive and finite, else std::invalid_argument, as new_rat_params).
std::vector<Guise> new_rat_guises(const CanonicalModel& cm, const std::string& individual, double size,
                                  const std::vector<RatParams>& met);

// The points of 0 … N − 1 that no guise predicts (they keep the start's prediction), in order.
std::vector<int> points_in_no_guise(int N, const std::vector<Guise>& guises);

// `pred` holds model.predict_world(prepared, 64, gating), `prepared` was made from `raw`. For every frame of rat index `rat`,
// each guise's points are replaced by their prediction in that guise: the guise's parameters stand in for
// canonical().rats[rat] while that rat's frames are prepared (its initial guess depends on C_P) and predicted
// again (a guise that holds the rat's own C, T, as a model that met one rat gives, predicts the same and is skipped).
// canonical().rats[rat] is the same after as before, also when this throws.
void predict_in_guises(RatBodyFormer& model, int rat, const std::vector<Guise>& guises, const std::vector<Frame>& raw,
                       const std::vector<PreparedFrame>& prepared, std::vector<Eigen::MatrixXd>& pred,
                       Gating gating = Gating::apply);

}  // namespace ratbody::model
