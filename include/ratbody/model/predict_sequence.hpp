// One rat's keypoints over a session to body surface points (and, when asked, whole surfaces), with one model or
// an ensemble: the one prediction loop that `ratbody predict`, the Python module and bench_predict share.
//
//   model::KeypointSequence seq{frames, xyz};            // F frame numbers, F × K × 3 mm (+z up), NaN: missing
//   model::SequenceOptions o;  o.meshes = true;
//   model::predict_sequence({&m}, seq, o, [&](const model::SequenceChunk& c) { /* write c's frames */ });
//
// The steps, per model: keypoint smoothing in time (optional, over the whole session), a rat the model has not met
// gets new-rat parameters from all its frames and, optionally, each point in the guise of the met rat that carries
// its bead (model/new_rat.hpp); then chunk by chunk: prepare (the ARAP initial guess, by one solver for every
// chunk), predict_world, predict_in_guises; an ensemble's prediction is its members' mean and each point's spread
// the members' RMS distance from it; dense_surfaces (ARAP of the whole surface onto the mean) with meshes. A
// frame's result does not depend on the chunk size or on the frames around it (except through the smoothing and
// the new rat's size, which read the whole session): tests/test_model_predict_sequence.cpp.
//
// Points and meshes are handed to the sink a chunk at a time. The KeypointSequence form holds the keypoints whole
// (F × K × 3); the KeypointChunks form reads them a chunk at a time (a file too large to hold: `ratbody predict`
// through io::KeypointStream), one pass for a new rat's size and one for the prediction, and gives the same bytes.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

struct KeypointSequence {
  std::vector<int> frames;  // F frame numbers, distinct, in time order (the smoothing walks them in this order)
  std::vector<double> xyz;  // F × K × 3, mm, +z up, in the models' keypoint order; a keypoint with a NaN is missing
  // Surface landmarks beyond the keypoints (model/surface_landmarks.hpp: "tail:0.3", ...; from a keypoint map's
  // "surface_landmarks"), F × L × 3 mm, NaN missing: with meshes, the dense surface is pulled onto them.
  std::vector<std::string> landmark_names;
  std::vector<double> landmark_xyz;
};

struct SequenceOptions {
  std::string session = "predict";  // the frames' session and individual names (a met rat is predicted as it was trained)
  std::string individual = "rat";
  bool new_rat_guises = true;  // a new rat's points each in the guise of the met rat that carries its bead
  bool meshes = false;         // also the dense surface of every predicted frame
  FloorBound floor;            // with meshes: the floor the dense surface may not go through (none by default)
  // Keypoint smoothing in time before predicting: off, automatic (σ per keypoint by cross-validation), or one σ
  // in frames for every keypoint ([0, 1000]).
  enum class Smoothing { off, automatic, sigma } smoothing = Smoothing::off;
  double smoothing_sigma_frames = 0;
  size_t chunk_frames = 256;  // frames per chunk (>= 1): the sink's unit, and what bounds memory
  // The initial guess's solver, the same for every chunk (by_frame_count is refused: it would make a frame's
  // result depend on the chunk size). batched: on the model's backend in float (fastest on vk for chunks of 16
  // frames or more); cholmod: CHOLMOD in double on the CPU.
  InitialGuessSolver initial_guess = InitialGuessSolver::batched;
  // Called after each chunk with the frames done so far (for a progress line).
  std::function<void(size_t frames_done, size_t frames_total)> progress;
  // Called after each stage of each chunk with its name: "guess" (prepare), "network" (predict_world), "guises"
  // (predict_in_guises), "dense" (dense_surfaces); summed over the members of an ensemble. For benchmarks.
  std::function<void(const char* stage)> stage_done;
};

// One chunk of the session, in the sequence's order: every frame of the chunk, predicted or not.
struct SequenceChunk {
  size_t first = 0;                // index in the sequence of the chunk's first frame
  std::vector<int> frames;         // the chunk's frame numbers
  std::vector<uint8_t> predicted;  // per frame: 1 where the frame had enough keypoints (3, and a heading)
  std::vector<float> points;       // frames × N × 3, mm (the ensemble's mean); NaN where not predicted
  // frames × N, mm: the members' RMS distance from the mean, sqrt(mean_m |x_m − x̄|²) (as `ratbody eval` computes an
  // ensemble's spread); only for an ensemble (empty with one model); NaN where not predicted.
  std::vector<float> spread_mm;
  std::vector<float> vertices;     // frames × V × 3 with meshes (on the first model's surface), NaN where not predicted; else empty
  // With meshes and a floor: per frame, the vertices that lay more than the margin below the floor before the bound
  // held them (0 where not predicted or the frame had no floor); else empty.
  std::vector<int> below_floor;
  // With a model that keeps its training poses (RatBodyFormer::novelty_gate): per frame, the first model's pose
  // novelty (mm; NaN where not predicted or not judged); else empty.
  std::vector<float> novelty_mm;
};

struct SequenceSummary {
  size_t frames = 0, predicted = 0;
  bool new_rat = false;  // the individual is not one the (first) model met
  double size = 0;       // the rat's size in the first model: read off its keypoints (new rats), else its trained size
  int guises = 0;        // guises the first model predicted a new rat's points in
  int points_in_guises = 0;  // of its N points, those predicted in a guise (the rest with the met rats' mean)
  std::vector<double> smoothing_sigma_frames;  // the σ each keypoint was smoothed with (empty when not smoothed)
  // With meshes and a floor: frames whose surface went through the floor before the bound, and their vertices
  // (summed over frames); frames with no floor (no paw observed, under lowest_paw).
  size_t frames_through_floor = 0, vertices_through_floor = 0, frames_without_floor = 0;
  // With a model that keeps its training poses: the limit beyond which a frame is novel (0: no such model), the
  // predicted frames beyond it or not judged (no body frame), and whether the gate faded the correction out there.
  double novelty_limit_mm = 0;
  size_t novel_frames = 0, frames_not_judged = 0;
  bool novelty_gate_applied = false;
};

// A session's keypoints read a chunk at a time.
struct KeypointChunks {
  std::vector<int> frames;                  // every frame number of the session, in order (distinct)
  std::vector<std::string> landmark_names;  // as KeypointSequence's
  std::function<void()> rewind;             // back to the first frame
  // Replaces `chunk`'s frames, xyz and landmark_xyz with the next up to n frames (exactly n but at the end, so the
  // chunks fall where the whole sequence's would); false, with nothing given, after the last.
  std::function<bool(size_t n, KeypointSequence& chunk)> next;
};

// Predicts `keypoints` with `models` (one, or an ensemble's members: the same keypoint and point names, in the same
// order) and hands every chunk to `sink` in order. InputError on keypoints of the wrong size, infinite coordinates,
// repeated frame numbers, no frames, landmarks of the wrong size or unknown names, one model object given twice, a smoothing σ out of range, chunk_frames 0, members with other keypoints or
// points than the first (naming the member by index). A session where no frame can be predicted is no error here
// (summary.predicted is 0; the callers say what they need). A frame is predicted where every member could. The models are the same
// after the call as before (a new rat's parameters and the solver choice are not kept), also when it throws.
SequenceSummary predict_sequence(const std::vector<RatBodyFormer*>& models, const KeypointSequence& keypoints,
                                 const SequenceOptions& options, const std::function<void(const SequenceChunk&)>& sink);
// The same, the keypoints read a chunk at a time: memory bounded by the chunk (plus 4 bytes a frame for the frame
// numbers and, for a new rat, 8 for its size's ratios), except with smoothing, which gathers the whole session first.
// The same results as the KeypointSequence form of the same keypoints; also InputError when the chunks' frames are
// not `frames`.
SequenceSummary predict_sequence(const std::vector<RatBodyFormer*>& models, KeypointChunks& keypoints, const SequenceOptions& options,
                                 const std::function<void(const SequenceChunk&)>& sink);

}  // namespace ratbody::model
