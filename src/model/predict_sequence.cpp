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

namespace {

// What both forms share: the checks of the request, the members, and the chunk step.
class Run {
 public:
  Run(const std::vector<RatBodyFormer*>& models, const SequenceOptions& o, const std::vector<std::string>& landmark_names)
      : models_(models), o_(o), first_(check(models, o)) {
    L_ = landmark_names.size();
    if (L_ > 0 && o.meshes) {
      landmarks_.names = landmark_names;
      landmarks_.places = surface_landmark_places(first_, landmarks_.names);
    }
  }

  // The members, each with the session's rat (a new one: `size` read off its keypoints by `size_of` on first need).
  void start(const std::function<double(const CanonicalModel&)>& size_of) {
    for (RatBodyFormer* m : models_) {
      auto& mb = *members_.emplace_back(std::make_unique<Member>(*m, o_.initial_guess));
      CanonicalModel& cm = m->canonical();
      mb.new_rat = cm.rat_index(o_.individual) < 0;
      if (mb.new_rat) {
        cm.rats.push_back(cm.new_rat_params(o_.individual, size_of(cm), mb.met));
        if (o_.new_rat_guises) mb.guises = new_rat_guises(cm, o_.individual, cm.rats.back().size, mb.met);
      }
      mb.rat = cm.rat_index(o_.individual);
    }
    if (const auto& g = members_.front()->m.novelty_gate()) summary.novelty_limit_mm = g->limit_mm;
    summary.novelty_gate_applied = members_.front()->m.gates();
    summary.new_rat = members_.front()->new_rat;
    summary.size = first_.rats[members_.front()->rat].size;
    summary.guises = static_cast<int>(members_.front()->guises.size());
    if (!members_.front()->guises.empty())
      summary.points_in_guises = first_.N() - static_cast<int>(points_in_no_guise(first_.N(), members_.front()->guises).size());
  }

  // One chunk: its frames (the sequence's frames c0 ...), `landmark_xyz` its frames' landmarks (C x L x 3).
  void chunk(const std::vector<Frame>& chunk, size_t c0, const double* landmark_xyz, const std::function<void(const SequenceChunk&)>& sink) {
    const size_t M = members_.size(), nv = static_cast<size_t>(first_.surface.num_vertices()), C = chunk.size(), L = L_;
    const int N = first_.N();
    const auto stage = [&](const char* name) {
      if (o_.stage_done) o_.stage_done(name);
    };
    // Each member's prepared frames and predictions, and where in the chunk each prepared frame is (prepare keeps
    // the frames' order and leaves out those it cannot predict).
    std::vector<std::vector<PreparedFrame>> prepared(M);
    std::vector<std::vector<Eigen::MatrixXd>> points(M);
    std::vector<std::vector<long>> of_frame(M, std::vector<long>(C, -1));
    for (size_t i = 0; i < M; ++i) {
      Member& mb = *members_[i];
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
    const auto& gate = members_.front()->m.novelty_gate();
    if (gate) out.novelty_mm.assign(C, std::nanf(""));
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
      if (gate) {  // the first model's novelty of the frame: flagged beyond its limit
        const auto& d = prepared[0][static_cast<size_t>(of_frame[0][f])].novelty_mm;
        if (d) out.novelty_mm[f] = static_cast<float>(*d);
        if (!d) ++summary.frames_not_judged;
        else if (*d > gate->limit_mm) ++summary.novel_frames;
      }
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
      if (o_.meshes) {
        dense_frames.push_back(prepared[0][static_cast<size_t>(of_frame[0][f])]);
        dense_points.push_back(std::move(mean));
        dense_row.push_back(f);
      }
    }
    if (o_.meshes) {
      out.vertices.assign(C * nv * 3, std::nanf(""));
      DenseSurfaceOptions dense;
      dense.floor = o_.floor;
      if (!landmarks_.places.empty()) {
        landmarks_.world.clear();
        for (size_t row : dense_row) {
          const double* x = landmark_xyz + row * L * 3;
          landmarks_.world.push_back(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(x, static_cast<Eigen::Index>(L), 3));
        }
        dense.targets = &landmarks_;
      }
      const auto V = dense_surfaces(first_, dense_frames, dense_points, dense);
      if (o_.floor.source != FloorBound::Source::none) out.below_floor.assign(C, 0);
      for (size_t k = 0; k < V.size(); ++k) {
        for (size_t v = 0; v < nv; ++v)
          for (int c = 0; c < 3; ++c)
            out.vertices[(dense_row[k] * nv + v) * 3 + c] = static_cast<float>(V[k].vertices(static_cast<Eigen::Index>(v), c));
        if (o_.floor.source == FloorBound::Source::none) continue;
        out.below_floor[dense_row[k]] = V[k].below_floor;
        if (!std::isfinite(V[k].floor_mm)) ++summary.frames_without_floor;
        if (V[k].below_floor > 0) ++summary.frames_through_floor, summary.vertices_through_floor += size_t(V[k].below_floor);
      }
      stage("dense");
    }
    sink(out);
  }

  SequenceSummary summary;

 private:
  static const CanonicalModel& check(const std::vector<RatBodyFormer*>& models, const SequenceOptions& o) {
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
    return first;
  }

  const std::vector<RatBodyFormer*>& models_;
  const SequenceOptions& o_;
  const CanonicalModel& first_;
  size_t L_ = 0;
  SurfaceTargets landmarks_;
  std::vector<std::unique_ptr<Member>> members_;
};

void check_landmark_size(size_t coordinates, size_t frames, size_t L) {
  if (coordinates != frames * L * 3)
    throw InputError("predict: " + std::to_string(coordinates) + " landmark coordinates for " + std::to_string(frames) + " frames of " +
                     std::to_string(L) + " landmarks (F x L x 3)");
}

}  // namespace

SequenceSummary predict_sequence(const std::vector<RatBodyFormer*>& models, const KeypointSequence& keypoints,
                                 const SequenceOptions& o, const std::function<void(const SequenceChunk&)>& sink) {
  Run run(models, o, keypoints.landmark_names);
  const int K = models.front()->canonical().K();
  std::vector<Frame> frames = frames_of(keypoints, K, o);
  const size_t L = keypoints.landmark_names.size();
  check_landmark_size(keypoints.landmark_xyz.size(), keypoints.frames.size(), L);
  run.summary.frames = frames.size();
  run.summary.smoothing_sigma_frames = smooth(o, K, frames);
  run.start([&](const CanonicalModel& cm) { return cm.keypoint_length_params(o.individual, frames).c_b(0); });
  for (size_t c0 = 0; c0 < frames.size(); c0 += o.chunk_frames) {
    const size_t c1 = std::min(frames.size(), c0 + o.chunk_frames);
    const std::vector<Frame> chunk(frames.begin() + static_cast<std::ptrdiff_t>(c0), frames.begin() + static_cast<std::ptrdiff_t>(c1));
    run.chunk(chunk, c0, keypoints.landmark_xyz.data() + c0 * L * 3, sink);
    if (o.progress) o.progress(c1, frames.size());
  }
  return run.summary;
}

SequenceSummary predict_sequence(const std::vector<RatBodyFormer*>& models, KeypointChunks& keypoints, const SequenceOptions& o,
                                 const std::function<void(const SequenceChunk&)>& sink) {
  // Smoothing in time reads the whole session: the chunks are gathered into one sequence.
  if (o.smoothing != SequenceOptions::Smoothing::off) {
    KeypointSequence all, part;
    all.landmark_names = keypoints.landmark_names;
    keypoints.rewind();
    while (keypoints.next(o.chunk_frames, part)) {
      all.frames.insert(all.frames.end(), part.frames.begin(), part.frames.end());
      all.xyz.insert(all.xyz.end(), part.xyz.begin(), part.xyz.end());
      all.landmark_xyz.insert(all.landmark_xyz.end(), part.landmark_xyz.begin(), part.landmark_xyz.end());
    }
    return predict_sequence(models, all, o, sink);
  }
  Run run(models, o, keypoints.landmark_names);
  const int K = models.front()->canonical().K();
  const size_t F = keypoints.frames.size(), L = keypoints.landmark_names.size();
  if (F == 0) throw InputError("predict: no frames");
  {  // distinct frame numbers (frames_of checks them within a chunk; this across the session)
    std::vector<int> sorted = keypoints.frames;
    std::sort(sorted.begin(), sorted.end());
    if (const auto it = std::adjacent_find(sorted.begin(), sorted.end()); it != sorted.end())
      throw InputError("predict: frame number " + std::to_string(*it) + " is given twice");
  }
  // Each chunk as the model's frames, checked against the frame numbers given up front.
  size_t done = 0;
  KeypointSequence part;
  const auto next = [&](std::vector<Frame>& frames) {
    if (!keypoints.next(o.chunk_frames, part)) return false;
    frames = frames_of(part, K, o);
    check_landmark_size(part.landmark_xyz.size(), part.frames.size(), L);
    if (done + part.frames.size() > F || !std::equal(part.frames.begin(), part.frames.end(), keypoints.frames.begin() + static_cast<std::ptrdiff_t>(done)))
      throw InputError("predict: the chunks' frames are not the session's frames, in order");
    return true;
  };
  run.summary.frames = F;
  std::vector<Frame> frames;
  run.start([&](const CanonicalModel& cm) {  // a new rat's size: a pass over the session, one ratio a frame
    std::vector<double> ratios;
    keypoints.rewind(), done = 0;
    while (next(frames)) {
      for (const Frame& f : frames) ratios.push_back(cm.keypoint_length_ratio(o.individual, f));
      done += frames.size();
    }
    return cm.keypoint_length_size(o.individual, std::move(ratios));
  });
  keypoints.rewind(), done = 0;
  while (next(frames)) {
    run.chunk(frames, done, part.landmark_xyz.data(), sink);
    done += frames.size();
    if (o.progress) o.progress(done, F);
  }
  if (done != F) throw InputError("predict: the chunks held " + std::to_string(done) + " of the session's " + std::to_string(F) + " frames");
  return run.summary;
}

}  // namespace ratbody::model
