// model::predict_sequence (include/ratbody/model/predict_sequence.hpp): a frame's points and mesh do not depend on
// the chunk it was predicted in, an ensemble of one model twice has spread 0 and the model's own points, and the
// models are as before afterwards. The shipped model (a rat new to it: new-rat parameters and 3 guises) on the
// shipped DANNCE fixture.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "ratbody/error.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/model/predict_sequence.hpp"
#include "ratbody/model/shipped_model.hpp"
#include "support/vk_fixture.hpp"

using namespace ratbody;

namespace {

const std::string kDannce = std::string(RATBODY_SHARED_DIR) + "/fixtures/dannce/save_data_AVG.mat";
const std::string kMap = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22.json";

// The fixture's first `frames` frames in the model's keypoint order, NaN where missing.
model::KeypointSequence fixture(const model::CanonicalModel& cm, size_t frames) {
  const io::KeypointTrack kp = io::read_keypoints(kDannce, io::KeypointFormat::dannce, io::read_keypoint_map(kMap));
  model::KeypointSequence s;
  for (size_t f = 0; f < frames; ++f) {
    s.frames.push_back(kp.frames[f]);
    for (const auto& name : cm.keypoint_names) {
      const auto it = std::find(kp.keypoint_names.begin(), kp.keypoint_names.end(), name);
      const size_t k = static_cast<size_t>(it - kp.keypoint_names.begin());
      for (int c = 0; c < 3; ++c) s.xyz.push_back(it != kp.keypoint_names.end() && kp.is_observed(f, k) ? kp.point(f, k)[c] : NAN);
    }
  }
  return s;
}

// Every chunk's arrays joined, in order.
struct Whole {
  std::vector<int> frames;
  std::vector<uint8_t> predicted;
  std::vector<float> points, spread, vertices;
  size_t chunks = 0;
};

Whole run(const std::vector<model::RatBodyFormer*>& models, const model::KeypointSequence& s, model::SequenceOptions o) {
  Whole w;
  o.progress = [&](size_t done, size_t total) {
    EXPECT_LE(done, total);
    EXPECT_EQ(done, w.frames.size()) << "progress after each chunk, with the frames done so far";
  };
  model::predict_sequence(models, s, o, [&](const model::SequenceChunk& c) {
    EXPECT_EQ(c.first, w.frames.size());
    w.frames.insert(w.frames.end(), c.frames.begin(), c.frames.end());
    w.predicted.insert(w.predicted.end(), c.predicted.begin(), c.predicted.end());
    w.points.insert(w.points.end(), c.points.begin(), c.points.end());
    w.spread.insert(w.spread.end(), c.spread_mm.begin(), c.spread_mm.end());
    w.vertices.insert(w.vertices.end(), c.vertices.begin(), c.vertices.end());
    ++w.chunks;
  });
  return w;
}

bool same_bytes(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// `frames` of 16 or more: where prepare chose its solver by how many frames share their observed keypoints, the
// chunk of 64 would be solved batched and the chunks of 1 and 7 by CHOLMOD (different bytes).
void chunk_sizes_give_the_same_bytes(Backend& be, size_t frames, bool meshes) {
  auto m = model::load_shipped_model(be);
  const auto rats = m->canonical().rats.size();
  const auto seq = fixture(m->canonical(), frames);
  model::SequenceOptions o;
  o.meshes = meshes;
  std::vector<Whole> runs;
  for (size_t chunk : {size_t(1), size_t(7), size_t(64)}) {
    o.chunk_frames = chunk;
    runs.push_back(run({m.get()}, seq, o));
    EXPECT_EQ(runs.back().chunks, (frames + chunk - 1) / chunk);
  }
  EXPECT_EQ(m->canonical().rats.size(), rats) << "the new rat's parameters are not kept";
  EXPECT_EQ(m->initial_guess_solver(), model::InitialGuessSolver::by_frame_count) << "the solver choice is not kept";
  const auto& a = runs.front();
  ASSERT_EQ(a.frames, seq.frames);
  EXPECT_GT(std::count(a.predicted.begin(), a.predicted.end(), 1), long(frames) / 2);
  ASSERT_EQ(a.points.size(), frames * m->canonical().N() * 3);
  EXPECT_TRUE(a.spread.empty()) << "one model has no spread";
  if (meshes) ASSERT_EQ(a.vertices.size(), frames * m->canonical().surface.num_vertices() * 3);
  else EXPECT_TRUE(a.vertices.empty());
  for (size_t r = 1; r < runs.size(); ++r) {
    EXPECT_EQ(runs[r].predicted, a.predicted) << "run " << r;
    EXPECT_TRUE(same_bytes(runs[r].points, a.points)) << "points: chunk size " << (r == 1 ? 7 : 64) << " against 1";
    EXPECT_TRUE(same_bytes(runs[r].vertices, a.vertices)) << "vertices: chunk size " << (r == 1 ? 7 : 64) << " against 1";
  }
}

TEST(ModelPredictSequence, chunk_sizes_1_7_64_give_the_same_bytes_ref) {
  auto be = test::ref_backend();
  chunk_sizes_give_the_same_bytes(*be, 18, false);
}

TEST(ModelPredictSequence, chunk_sizes_1_7_64_give_the_same_meshes_ref) {
  auto be = test::ref_backend();
  chunk_sizes_give_the_same_bytes(*be, 8, true);
}

TEST(ModelPredictSequence, chunk_sizes_1_7_64_give_the_same_bytes_vk) {
  auto be = test::vk_backend();
  chunk_sizes_give_the_same_bytes(*be, 18, false);
}

TEST(ModelPredictSequence, the_same_model_twice_is_the_model_with_spread_0) {
  auto be = test::ref_backend();
  auto m = model::load_shipped_model(*be), again = model::load_shipped_model(*be);
  const auto seq = fixture(m->canonical(), 12);
  model::SequenceOptions o;
  o.chunk_frames = 5;
  const Whole one = run({m.get()}, seq, o), twice = run({m.get(), again.get()}, seq, o);
  EXPECT_THROW(run({m.get(), m.get()}, seq, o), InputError) << "one model object twice (its new rat would be added twice)";
  EXPECT_TRUE(same_bytes(twice.points, one.points));
  ASSERT_EQ(twice.spread.size(), 12u * m->canonical().N());
  const size_t N = m->canonical().N();
  for (size_t f = 0; f < 12; ++f)
    for (size_t j = 0; j < N; ++j) {
      if (one.predicted[f]) EXPECT_EQ(twice.spread[f * N + j], 0.0f);
      else EXPECT_TRUE(std::isnan(twice.spread[f * N + j]));
    }
}

TEST(ModelPredictSequence, bad_requests_are_refused) {
  auto be = test::ref_backend();
  auto m = model::load_shipped_model(*be);
  auto seq = fixture(m->canonical(), 3);
  const auto sink = [](const model::SequenceChunk&) {};
  model::SequenceOptions o;
  o.chunk_frames = 0;
  EXPECT_THROW(model::predict_sequence({m.get()}, seq, o, sink), InputError);
  o.chunk_frames = 2;
  o.initial_guess = model::InitialGuessSolver::by_frame_count;
  EXPECT_THROW(model::predict_sequence({m.get()}, seq, o, sink), InputError);
  o.initial_guess = model::InitialGuessSolver::cholmod;
  auto wrong = seq;
  wrong.xyz.pop_back();
  EXPECT_THROW(model::predict_sequence({m.get()}, wrong, o, sink), InputError);
  auto twice = seq;
  twice.frames[1] = twice.frames[0];
  try {
    model::predict_sequence({m.get()}, twice, o, sink);
    ADD_FAILURE() << "a repeated frame number was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is given twice"), std::string::npos) << e.what();
  }
  auto inf = seq;
  inf.xyz[0] = inf.xyz[1] = inf.xyz[2] = INFINITY;
  EXPECT_THROW(model::predict_sequence({m.get()}, inf, o, sink), InputError);
  // A member with other points.
  auto other = model::load_shipped_model(*be);
  other->canonical().point_names.back() += "_x";
  try {
    model::predict_sequence({m.get(), other.get()}, seq, o, sink);
    ADD_FAILURE() << "a member with other points was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("member 2 has other points"), std::string::npos) << e.what();
  }
}

}  // namespace

// The KeypointChunks form (a file read a chunk at a time, as `ratbody predict` reads one) gives the KeypointSequence
// form's bytes: points, meshes pulled onto the map's surface landmarks, the new rat's size (read in its own pass over
// the chunks); with smoothing, the chunks are gathered first. Chunks of 5 from the source, 4 for the prediction.
TEST(ModelPredictSequence, chunks_from_a_source_give_the_sequence_bytes) {
  auto be = test::ref_backend();
  auto m = model::load_shipped_model(*be);
  model::KeypointSequence seq = fixture(m->canonical(), 10);
  const io::KeypointMap map = io::read_keypoint_map(kMap);
  const io::KeypointTrack marks = io::landmark_track(io::read_source_points(kDannce, io::KeypointFormat::dannce, &map), map);
  seq.landmark_names = marks.keypoint_names;
  seq.landmark_xyz.assign(marks.xyz.begin(), marks.xyz.begin() + static_cast<std::ptrdiff_t>(10 * marks.num_keypoints() * 3));
  ASSERT_EQ(seq.landmark_names.size(), 2u);
  const size_t K = static_cast<size_t>(m->canonical().K()), L = seq.landmark_names.size();
  size_t at = 0, rewinds = 0;
  model::KeypointChunks chunks;
  chunks.frames = seq.frames, chunks.landmark_names = seq.landmark_names;
  chunks.rewind = [&] { at = 0, ++rewinds; };
  chunks.next = [&](size_t n, model::KeypointSequence& out) {
    const size_t a = at, b = std::min(seq.frames.size(), at + std::min<size_t>(n, 5));  // the source's own reads
    out.frames.assign(seq.frames.begin() + a, seq.frames.begin() + b);
    out.xyz.assign(seq.xyz.begin() + a * K * 3, seq.xyz.begin() + b * K * 3);
    out.landmark_xyz.assign(seq.landmark_xyz.begin() + a * L * 3, seq.landmark_xyz.begin() + b * L * 3);
    at = b;
    return a < b;
  };
  model::SequenceOptions o;
  o.meshes = true, o.chunk_frames = 4;
  o.floor.source = model::FloorBound::Source::lowest_paw;
  for (bool smoothing : {false, true}) {
    o.smoothing = smoothing ? model::SequenceOptions::Smoothing::sigma : model::SequenceOptions::Smoothing::off;
    o.smoothing_sigma_frames = 1.5;
    const Whole whole = run({m.get()}, seq, o);
    Whole streamed;
    rewinds = 0;
    const model::SequenceSummary sum = model::predict_sequence({m.get()}, chunks, o, [&](const model::SequenceChunk& c) {
      EXPECT_EQ(c.first, streamed.frames.size());
      streamed.frames.insert(streamed.frames.end(), c.frames.begin(), c.frames.end());
      streamed.predicted.insert(streamed.predicted.end(), c.predicted.begin(), c.predicted.end());
      streamed.points.insert(streamed.points.end(), c.points.begin(), c.points.end());
      streamed.vertices.insert(streamed.vertices.end(), c.vertices.begin(), c.vertices.end());
      ++streamed.chunks;
    });
    EXPECT_TRUE(sum.new_rat);
    EXPECT_EQ(rewinds, smoothing ? 1u : 2u) << "one pass for the new rat's size, one for the prediction";
    EXPECT_EQ(streamed.chunks, whole.chunks);
    EXPECT_EQ(streamed.frames, whole.frames);
    EXPECT_EQ(streamed.predicted, whole.predicted);
    EXPECT_TRUE(same_bytes(streamed.points, whole.points)) << "smoothing " << smoothing;
    EXPECT_TRUE(same_bytes(streamed.vertices, whole.vertices)) << "smoothing " << smoothing;
  }
  // Chunks whose frames are not the session's are refused.
  chunks.frames.back() += 1000;
  o.smoothing = model::SequenceOptions::Smoothing::off;
  EXPECT_THROW(model::predict_sequence({m.get()}, chunks, o, [](const model::SequenceChunk&) {}), InputError);
}
