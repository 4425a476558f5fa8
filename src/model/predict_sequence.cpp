// One rat's session through one model or an ensemble, chunk by chunk (include/ratbody/model/predict_sequence.hpp).
#include "ratbody/model/predict_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>

#include "ratbody/error.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/keypoint_smoothing.hpp"
#include "ratbody/model/new_rat.hpp"
#include "ratbody/model/surface_landmarks.hpp"

namespace ratbody::model {
namespace {

// The sequence's keypoints as the model's frames: a keypoint is observed when none of its coordinates is NaN.
std::vector<Frame> frames_of(const KeypointSequence& s, int K, const SequenceOptions& o) {
  const size_t F = s.frames.size();
  if (s.xyz.size() != F * K * 3)
    throw InputError("predict: " + std::to_string(s.xyz.size()) + " coordinates for " + std::to_string(F) + " frames of " +
                     std::to_string(K) + " keypoints (expected frames x " + std::to_string(K) + " x 3)");
  if (F == 0) throw InputError("predict: no frames");
  std::set<int> seen;
  std::vector<Frame> frames(F);
  for (size_t f = 0; f < F; ++f) {
    if (!seen.insert(s.frames[f]).second) throw InputError("predict: frame number " + std::to_string(s.frames[f]) + " is given twice");
    Frame& fr = frames[f];
    fr.session = o.session, fr.individual = o.individual, fr.frame = s.frames[f];
    fr.keypoints = Eigen::MatrixXd::Zero(K, 3);
    fr.observed.assign(K, false);
    for (int k = 0; k < K; ++k) {
      const double* p = &s.xyz[(f * K + k) * 3];
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) continue;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        throw InputError("predict: keypoint " + std::to_string(k) + " of frame " + std::to_string(s.frames[f]) +
                         " is infinite (use NaN for a missing keypoint)");
      fr.observed[k] = true;
      for (int c = 0; c < 3; ++c) fr.keypoints(k, c) = p[c];
    }
  }
  return frames;
}

std::vector<double> smooth(const SequenceOptions& o, int K, std::vector<Frame>& frames) {
  using S = SequenceOptions::Smoothing;
  if (o.smoothing == S::off) return {};
  if (o.smoothing == S::sigma && !(std::isfinite(o.smoothing_sigma_frames) && o.smoothing_sigma_frames >= 0 && o.smoothing_sigma_frames <= 1000))
    throw InputError("predict: the smoothing sigma must be in [0, 1000] frames, got " + std::to_string(o.smoothing_sigma_frames));
  KeypointSmoothing s{std::vector<double>(K, o.smoothing_sigma_frames), 2};
  if (o.smoothing == S::automatic) s = choose_keypoint_smoothing(frames, s.degree).smoothing;
  smooth_keypoints(frames, s);
  return s.sigma_frames;
}

// A member of the run: its model with the rat's parameters (and guises) for this session, put back as they were
// when the run ends, however it ends.
struct Member {
  RatBodyFormer& m;
  std::vector<RatParams> met;
  InitialGuessSolver solver;
  std::vector<Guise> guises;
  int rat = -1;
  bool new_rat = false;
  Member(RatBodyFormer& model, InitialGuessSolver s) : m(model), met(model.canonical().rats), solver(model.initial_guess_solver()) {
    m.set_initial_guess_solver(s);
  }
  ~Member() {
    m.canonical().rats = met;
    m.set_initial_guess_solver(solver);
  }
  Member(const Member&) = delete;
  Member& operator=(const Member&) = delete;
};

}  // namespace

SequenceSummary predict_sequence(const std::vector<RatBodyFormer*>& models, const KeypointSequence& keypoints,
                                 const SequenceOptions& o, const std::function<void(const SequenceChunk&)>& sink) {
  if (models.empty() || std::find(models.begin(), models.end(), nullptr) != models.end())
    throw InputError("predict: no model (or a null one) given");
  for (size_t i = 0; i < models.size(); ++i)
    if (std::find(models.begin(), models.begin() + static_cast<std::ptrdiff_t>(i), models[i]) != models.begin() + static_cast<std::ptrdiff_t>(i))
      throw InputError("predict: ensemble member " + std::to_string(i + 1) + " is the same model object as an earlier one (load the file twice)");
  if (o.chunk_frames == 0) throw InputError("predict: chunk_frames must be at least 1");
  if (o.initial_guess == InitialGuessSolver::by_frame_count)
    throw InputError("predict: the initial guess's solver must be batched or cholmod (by frame count, a frame's result would depend on the chunk size)");
  const CanonicalModel& first = models.front()->canonical();
  for (size_t i = 1; i < models.size(); ++i) {
    const CanonicalModel& c = models[i]->canonical();
    if (c.keypoint_names != first.keypoint_names)
      throw InputError("predict: ensemble member " + std::to_string(i + 1) + " has other keypoints than member 1 (an ensemble's models share them)");
    if (c.point_names != first.point_names)
      throw InputError("predict: ensemble member " + std::to_string(i + 1) + " has other points than member 1 (an ensemble's models share them)");
  }
  const int K = first.K(), N = first.N();
  std::vector<Frame> frames = frames_of(keypoints, K, o);
  // Landmarks: their places on the first model's surface, and each frame's targets.
  const size_t L = keypoints.landmark_names.size();
  if (keypoints.landmark_xyz.size() != keypoints.frames.size() * L * 3)
    throw InputError("predict: " + std::to_string(keypoints.landmark_xyz.size()) + " landmark coordinates for " +
                     std::to_string(keypoints.frames.size()) + " frames of " + std::to_string(L) + " landmarks (F x L x 3)");
  SurfaceTargets landmarks;
  if (L > 0 && o.meshes) {
    landmarks.names = keypoints.landmark_names;
    landmarks.places = surface_landmark_places(first, landmarks.names);
  }
  std::map<int, size_t> row_of;  // frame number → row of the keypoints (and landmarks)
  for (size_t r = 0; r < keypoints.frames.size(); ++r) row_of[keypoints.frames[r]] = r;
  SequenceSummary summary;
  summary.frames = frames.size();
  summary.smoothing_sigma_frames = smooth(o, K, frames);

  std::vector<std::unique_ptr<Member>> members;
  for (RatBodyFormer* m : models) {
    auto& mb = *members.emplace_back(std::make_unique<Member>(*m, o.initial_guess));
    CanonicalModel& cm = m->canonical();
    mb.new_rat = cm.rat_index(o.individual) < 0;
    if (mb.new_rat) {
      cm.rats.push_back(cm.new_rat_params(o.individual, frames, mb.met));
      if (o.new_rat_guises) mb.guises = new_rat_guises(cm, o.individual, cm.rats.back().size, mb.met);
    }
    mb.rat = cm.rat_index(o.individual);
  }
  summary.new_rat = members.front()->new_rat;
  summary.size = first.rats[members.front()->rat].size;
  summary.guises = static_cast<int>(members.front()->guises.size());
  if (!members.front()->guises.empty())
    summary.points_in_guises = first.N() - static_cast<int>(points_in_no_guise(first.N(), members.front()->guises).size());
  const auto stage = [&](const char* name) {
    if (o.stage_done) o.stage_done(name);
  };

  const size_t M = members.size(), nv = static_cast<size_t>(first.surface.num_vertices());
  for (size_t c0 = 0; c0 < frames.size(); c0 += o.chunk_frames) {
    const size_t c1 = std::min(frames.size(), c0 + o.chunk_frames), C = c1 - c0;
    const std::vector<Frame> chunk(frames.begin() + static_cast<std::ptrdiff_t>(c0), frames.begin() + static_cast<std::ptrdiff_t>(c1));
    // Each member's prepared frames and predictions, and where in the chunk each prepared frame is (prepare keeps
    // the frames' order and leaves out those it cannot predict).
    std::vector<std::vector<PreparedFrame>> prepared(M);
    std::vector<std::vector<Eigen::MatrixXd>> points(M);
    std::vector<std::vector<long>> of_frame(M, std::vector<long>(C, -1));
    for (size_t i = 0; i < M; ++i) {
      Member& mb = *members[i];
      prepared[i] = mb.m.prepare(chunk);
      stage("guess");
      points[i] = mb.m.predict_world(prepared[i]);
      stage("network");
      predict_in_guises(mb.m, mb.rat, mb.guises, chunk, prepared[i], points[i]);
      stage("guises");
      for (size_t k = 0, f = 0; k < prepared[i].size(); ++k, ++f) {
        while (chunk[f].frame != prepared[i][k].frame) ++f;
        of_frame[i][f] = static_cast<long>(k);
      }
    }
    SequenceChunk out;
    out.first = c0;
    out.predicted.assign(C, 0);
    out.points.assign(C * N * 3, std::nanf(""));
    if (M > 1) out.spread_mm.assign(C * N, std::nanf(""));
    std::vector<PreparedFrame> dense_frames;  // the first member's, of the frames every member predicted
    std::vector<Eigen::MatrixXd> dense_points;
    std::vector<size_t> dense_row;
    for (size_t f = 0; f < C; ++f) {
      out.frames.push_back(chunk[f].frame);
      bool all = true;
      for (size_t i = 0; i < M; ++i) all = all && of_frame[i][f] >= 0;
      if (!all) continue;
      out.predicted[f] = 1;
      ++summary.predicted;
      Eigen::MatrixXd mean = points[0][static_cast<size_t>(of_frame[0][f])];
      if (M > 1) {  // the members' mean, and each point's RMS distance from it
        for (size_t i = 1; i < M; ++i) mean += points[i][static_cast<size_t>(of_frame[i][f])];
        mean /= double(M);
        Eigen::VectorXd sq = Eigen::VectorXd::Zero(N);
        for (size_t i = 0; i < M; ++i) sq += (points[i][static_cast<size_t>(of_frame[i][f])] - mean).rowwise().squaredNorm();
        const Eigen::VectorXd spread = (sq / double(M)).cwiseSqrt();
        for (int j = 0; j < N; ++j) out.spread_mm[f * N + j] = static_cast<float>(spread(j));
      }
      for (int j = 0; j < N; ++j)
        for (int c = 0; c < 3; ++c) out.points[(f * N + j) * 3 + c] = static_cast<float>(mean(j, c));
      if (o.meshes) {
        dense_frames.push_back(prepared[0][static_cast<size_t>(of_frame[0][f])]);
        dense_points.push_back(std::move(mean));
        dense_row.push_back(f);
      }
    }
    if (o.meshes) {
      out.vertices.assign(C * nv * 3, std::nanf(""));
      DenseSurfaceOptions dense;
      dense.floor = o.floor;
      if (!landmarks.places.empty()) {
        landmarks.world.clear();
        for (const PreparedFrame& p : dense_frames) {
          const double* x = keypoints.landmark_xyz.data() + row_of.at(p.frame) * L * 3;
          landmarks.world.push_back(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(x, static_cast<Eigen::Index>(L), 3));
        }
        dense.targets = &landmarks;
      }
      const auto V = dense_surfaces(first, dense_frames, dense_points, dense);
      if (o.floor.source != FloorBound::Source::none) out.below_floor.assign(C, 0);
      for (size_t k = 0; k < V.size(); ++k) {
        for (size_t v = 0; v < nv; ++v)
          for (int c = 0; c < 3; ++c)
            out.vertices[(dense_row[k] * nv + v) * 3 + c] = static_cast<float>(V[k].vertices(static_cast<Eigen::Index>(v), c));
        if (o.floor.source == FloorBound::Source::none) continue;
        out.below_floor[dense_row[k]] = V[k].below_floor;
        if (!std::isfinite(V[k].floor_mm)) ++summary.frames_without_floor;
        if (V[k].below_floor > 0) ++summary.frames_through_floor, summary.vertices_through_floor += size_t(V[k].below_floor);
      }
      stage("dense");
    }
    sink(out);
    if (o.progress) o.progress(c1, frames.size());
  }
  return summary;
}

}  // namespace ratbody::model
