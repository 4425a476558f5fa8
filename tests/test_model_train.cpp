// RatBodyFormer end to end on a short simulated dataset: the canonical side, the untrained model equal to
// the ARAP initial guess, training that beats it, checkpoints that round-trip and name what is wrong, and
// --resume ending with the same bytes as an uninterrupted run.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/model/train.hpp"
#include "ratbody/sim/simulate.hpp"
#include "support/files.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {

struct Data {
  std::string dir;
  sim::Dataset d;
  std::vector<model::Frame> all, train, val, test;
};

// One dataset per test binary: the small preset (240 frames per session, 60 labelled).
const Data& data() {
  static const Data out = [] {
    Data x;
    x.dir = test::temp_path("model_small");
    sim::SimulateOptions o;
    o.out = x.dir;
    sim::simulate(o);
    x.d = sim::read_dataset(x.dir);
    x.all = model::dataset_frames(x.d);
    const auto& s = x.d.splits.at("D1-a");
    x.train = model::frames_in(x.all, s.train, true);
    x.val = model::frames_in(x.all, s.val, true);
    x.test = model::frames_in(x.all, s.test, true);
    return x;
  }();
  return out;
}

// Built once (the alignments take seconds); each test gets its own copy.
model::CanonicalModel canonical() {
  static const model::CanonicalModel cm = [] {
    const Data& x = data();
    std::set<std::string> rats;
    for (const auto& f : x.train) rats.insert(f.individual);
    return model::build_canonical(x.d, x.all, geom::read_mesh(x.dir + "/canonical.ply"), {rats.begin(), rats.end()});
  }();
  return cm;
}

model::ModelConfig small_config() {
  model::ModelConfig c;
  c.network.d = 32, c.network.heads = 4, c.network.hidden = 64, c.network.encoder_layers = 1, c.network.decoder_layers = 1;
  c.arap_iterations = 5;
  return c;
}

TEST(ModelTrain, canonical_side_places_every_marker_of_the_training_rat) {
  const auto cm = canonical();
  EXPECT_EQ(cm.K(), 10);
  EXPECT_EQ(cm.N(), 58) << "D1-a trains on the 7 week rat and its 58 beads";
  ASSERT_EQ(cm.rats.size(), 1u);
  EXPECT_EQ(cm.rats[0].individual, "rat_7w");
  // S̃ is this rat's own reference-frame surface: its alignment scale is 1 up to the fit.
  EXPECT_NEAR(cm.rats[0].c_b(0), 1.0, 0.03);
  EXPECT_LE(cm.surface.V.cwiseAbs().maxCoeff(), 1.0 + 1e-6) << "S̃ lies in [-1, 1]";
  EXPECT_GT(cm.unit_mm, 50);
  EXPECT_EQ(cm.features_b.cols(), cm.encoding.features());
  for (bool b : cm.points_of("rat_7w")) EXPECT_TRUE(b);
}

TEST(ModelTrain, untrained_model_is_the_initial_guess_and_training_beats_it) {
  auto be = test::vk_backend();
  model::RatBodyFormer m(*be, canonical(), small_config());
  const auto train = m.prepare(data().train), test = m.prepare(data().test);
  ASSERT_FALSE(test.empty());
  const auto before = model::evaluate_frames(m, test);
  EXPECT_GT(before.initial_mm, 3.0) << "the ARAP guess alone is mm off: something to learn";
  EXPECT_NEAR(before.model_mm, before.initial_mm, 1e-6 * before.initial_mm) << "zero head: model = initial guess";
  model::TrainOptions o;
  o.epochs = 25, o.batch = 8, o.lr = 2e-3, o.ct_every = 0;
  o.out = test::temp_path("beats.safetensors");
  model::train(m, train, {}, o);
  const auto after = model::evaluate_frames(m, test);
  std::printf("test mean L2: initial guess %.2f mm, trained %.2f mm\n", after.initial_mm, after.model_mm);
  EXPECT_LT(after.model_mm, 0.6 * after.initial_mm);
}

std::vector<std::vector<float>> weights(model::RatBodyFormer& m) {
  std::vector<std::vector<float>> w;
  for (auto& p : m.network().parameters()) w.push_back(m.backend().read(*p.value));
  return w;
}

TEST(ModelTrain, resume_ends_with_the_same_bytes_as_an_uninterrupted_run_and_checkpoints_round_trip) {
  auto be = test::vk_backend();
  model::TrainOptions o;
  o.epochs = 4, o.batch = 8, o.ct_every = 2, o.fit.steps = 5;
  o.dataset_dir = data().dir;
  o.calibration = &*data().d.calibration;
  o.out = test::temp_path("whole.safetensors");
  model::RatBodyFormer whole(*be, canonical(), small_config());
  const auto frames = whole.prepare(data().train), val = whole.prepare(data().val);
  const auto r = model::train(whole, frames, val, o);
  ASSERT_EQ(r.epochs.size(), 4u);
  EXPECT_TRUE(r.epochs[2].fitted) << "a C, T round before epoch 3";

  o.out = test::temp_path("cut.safetensors");
  model::RatBodyFormer cut(*be, canonical(), small_config());
  struct Interrupt {};
  EXPECT_THROW(model::train(cut, frames, val, o, [](const model::EpochReport& e) {
                 if (e.epoch == 3) throw Interrupt{};  // after epoch 3's checkpoint: the C, T round is behind it
               }),
               Interrupt);
  model::RatBodyFormer resumed(*be, canonical(), small_config());
  o.resume = true;
  const auto r2 = model::train(resumed, frames, val, o);
  ASSERT_EQ(r2.epochs.size(), 1u);
  EXPECT_EQ(weights(resumed), weights(whole));
  EXPECT_EQ(resumed.canonical().rats[0].c_b, whole.canonical().rats[0].c_b);

  // Other options than the interrupted run's: refused, naming the file.
  o.lr *= 2;
  model::RatBodyFormer other(*be, canonical(), small_config());
  EXPECT_NE(test::error_of([&] { model::train(other, frames, val, o); }).find("other training options"), std::string::npos);

  // The best model loads back and predicts the same points.
  auto loaded = model::load_checkpoint(test::temp_path("whole.safetensors"), *be);
  model::RatBodyFormer& best = *loaded;
  EXPECT_EQ(best.canonical().N(), whole.canonical().N());
  EXPECT_EQ(best.canonical().point_names, whole.canonical().point_names);
  const auto a = best.predict_world(best.prepare(data().test));
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a[0].allFinite());
}

TEST(ModelTrain, a_damaged_checkpoint_names_the_field) {
  auto be = test::ref_backend();
  model::RatBodyFormer m(*be, canonical(), small_config());
  const std::string path = test::temp_path("good.safetensors");
  model::save_checkpoint(path, m);
  auto f = io::read_safetensors(path);
  auto damaged = [&](auto change, const std::string& name) {
    auto g = f;
    change(g);
    const std::string p = test::temp_path(name);
    io::write_safetensors(p, g);
    return test::error_of([&] { model::load_checkpoint(p, *be); });
  };
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.tensors.erase("head.weight"); }, "a.st").find("\"head.weight\""), std::string::npos);
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.metadata.erase("point_names"); }, "b.st").find("point_names"), std::string::npos);
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.metadata["format"] = "other"; }, "c.st").find("format"), std::string::npos);
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.tensors["rat.0.c_b"].shape = {1, g.tensors["rat.0.c_b"].shape[0]}; }, "d.st").find("rat.0.c_b"), std::string::npos);
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.tensors["canonical.faces"].data[0] = 0.5f; }, "e.st").find("integers"),
            std::string::npos);
  model::TrainingState st;
  EXPECT_NE(test::error_of([&] { model::load_checkpoint(path, *be, &st); }).find("training"), std::string::npos);
}

}  // namespace
}  // namespace ratbody
