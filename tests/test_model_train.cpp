// RatBodyFormer end to end on a short simulated dataset: the canonical side, the untrained model equal to
// the ARAP initial guess, training that beats it, checkpoints that round-trip and name what is wrong, and
// --resume ending with the same bytes as an uninterrupted run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <Eigen/Geometry>
#include <random>
#include <set>

#include "ratbody/error.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/model/train.hpp"
#include "ratbody/sim/simulate.hpp"
#include "support/files.hpp"
#include "support/small_dataset.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {

using Data = test::SmallDataset;
const Data& data() { return test::small_dataset(); }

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

// A new rat's C is read off its head: the same for any pose of the rest of the body.
TEST(ModelTrain, keypoint_length_params_read_a_new_rats_size_off_its_head_whatever_its_pose) {
  const auto cm = canonical();
  const double s = 1.23;
  const Eigen::MatrixXd rest = cm.p_tilde * cm.unit_mm * s;
  const std::vector<int> head = cm.roles.head;
  ASSERT_EQ(head.size(), 5u) << "nose, eyes and ears";
  std::vector<model::Frame> frames;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int f = 0; f < 9; ++f) {
    model::Frame fr;
    fr.session = "s", fr.individual = "rat_new", fr.frame = f;
    // A curled, crouched body: every keypoint off the head drawn 20-40 % towards the head's centre.
    Eigen::MatrixXd P = rest;
    Eigen::RowVector3d centre = Eigen::RowVector3d::Zero();
    for (int i : head) centre += rest.row(i) / double(head.size());
    for (int i = 0; i < cm.K(); ++i)
      if (std::find(head.begin(), head.end(), i) == head.end()) P.row(i) = centre + (0.7 + 0.1 * u(rng)) * (rest.row(i) - centre);
    // Anywhere, facing anywhere.
    const Eigen::Matrix3d R = Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    fr.keypoints = (P * R.transpose()).rowwise() + Eigen::RowVector3d(500 * u(rng), 500 * u(rng), 20);
    fr.observed.assign(cm.K(), true);
    if (f == 0) fr.observed[head[0]] = false;  // four head keypoints are enough
    frames.push_back(fr);
  }
  const auto p = cm.keypoint_length_params("rat_new", frames);
  EXPECT_EQ(p.individual, "rat_new");
  EXPECT_NEAR(p.c_b.minCoeff(), s, 1e-9);
  EXPECT_NEAR(p.c_b.maxCoeff(), s, 1e-9);
  EXPECT_NEAR(p.c_p.mean(), s, 1e-9);
  EXPECT_EQ(p.t_b.cwiseAbs().maxCoeff(), 0.0);
  // The spread of all ten keypoints, which the size was read from before, is 15-30 % short here.
  auto spread = [](const Eigen::MatrixXd& X) {
    double sum = 0;
    int n = 0;
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      for (Eigen::Index j = i + 1; j < X.rows(); ++j) sum += (X.row(i) - X.row(j)).norm(), ++n;
    return sum / n;
  };
  EXPECT_LT(spread(frames[1].keypoints) / spread(cm.p_tilde * cm.unit_mm), 0.9 * s);
  // With one head keypoint or none, the frame's observed keypoints are used: here, the unposed rat.
  for (auto& fr : frames) {
    fr.keypoints = rest;
    fr.observed.assign(cm.K(), true);
    for (size_t h = 1; h < head.size(); ++h) fr.observed[head[h]] = false;
  }
  EXPECT_NEAR(cm.keypoint_length_params("rat_new", frames).c_b(0), s, 1e-9);
  // No frame of the rat with three keypoints: a clear error.
  for (auto& fr : frames) fr.individual = "rat_other";
  EXPECT_THROW(cm.keypoint_length_params("rat_new", frames), InputError);
}

model::ModelConfig small_config() {
  model::ModelConfig c;
  c.network.d = 32, c.network.heads = 4, c.network.hidden = 64, c.network.encoder_layers = 1, c.network.decoder_layers = 1;
  c.arap_iterations = 5;
  return c;
}

// A new rat starts from its own size and the met rats' mean T: the rounds move every training rat's T together,
// so T = 0 would give the network inputs it never saw.
TEST(ModelTrain, new_rat_params_take_the_size_off_the_keypoints_and_t_from_the_met_rats) {
  const auto cm = canonical();
  const double s = 0.87;
  std::vector<model::Frame> frames;
  for (int f = 0; f < 3; ++f) {
    model::Frame fr;
    fr.session = "s", fr.individual = "rat_new", fr.frame = f;
    fr.keypoints = cm.p_tilde * cm.unit_mm * s;
    fr.observed.assign(cm.K(), true);
    frames.push_back(fr);
  }
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 0.1);
  std::vector<model::RatParams> met;
  for (const char* name : {"rat_a", "rat_b", "rat_c"}) {
    auto r = model::RatParams::uniform(name, cm.K(), cm.N(), 1.0 + g(rng));
    r.size = 1.0 + g(rng);
    r.c_p = r.c_p.array() + 0.05 * Eigen::ArrayXd::NullaryExpr(cm.K(), [&] { return g(rng); });
    r.c_b = r.c_b.array() + 0.05 * Eigen::ArrayXd::NullaryExpr(cm.N(), [&] { return g(rng); });
    r.t_p = Eigen::MatrixXd::NullaryExpr(cm.K(), 3, [&] { return g(rng); });
    r.t_b = Eigen::MatrixXd::NullaryExpr(cm.N(), 3, [&] { return g(rng); });
    met.push_back(r);
  }
  const auto p = cm.new_rat_params("rat_new", frames, met);
  EXPECT_EQ(p.individual, "rat_new");
  EXPECT_NEAR(p.size, s, 1e-9) << "the size is read off the keypoints";
  // C: the met rats' C relative to their sizes, per keypoint and per point, times this rat's size.
  const Eigen::VectorXd rel_p = (met[0].c_p / met[0].size + met[1].c_p / met[1].size + met[2].c_p / met[2].size) / 3;
  const Eigen::VectorXd rel_b = (met[0].c_b / met[0].size + met[1].c_b / met[1].size + met[2].c_b / met[2].size) / 3;
  EXPECT_LT((p.c_p - s * rel_p).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((p.c_b - s * rel_b).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT(p.c_b.maxCoeff() - p.c_b.minCoeff(), 0.01) << "per point, not one number";
  const Eigen::MatrixXd mean_tp = (met[0].t_p + met[1].t_p + met[2].t_p) / 3, mean_tb = (met[0].t_b + met[1].t_b + met[2].t_b) / 3;
  EXPECT_LT((p.t_p - mean_tp).cwiseAbs().maxCoeff(), 1e-7);  // rounded to float
  EXPECT_LT((p.t_b - mean_tb).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_GT(p.t_p.cwiseAbs().maxCoeff(), 0.05);
  EXPECT_EQ(Eigen::MatrixXd(p.t_p.cast<float>().cast<double>()), p.t_p) << "float-exact, as a checkpoint holds it";
  // A met rat of unknown size (an older checkpoint): C is this rat's size alone, T still the mean.
  auto unsized = met;
  unsized[2].size = 0;
  const auto q = cm.new_rat_params("rat_new", frames, unsized);
  EXPECT_NEAR(q.c_b.minCoeff(), s, 1e-6);  // rounded to float
  EXPECT_NEAR(q.c_p.maxCoeff(), s, 1e-6);
  EXPECT_EQ(q.t_b, p.t_b);
  // No rat met: keypoint_length_params (T = 0).
  EXPECT_EQ(cm.new_rat_params("rat_new", frames, {}).t_p.cwiseAbs().maxCoeff(), 0.0);
  // A rat whose size is known (training's new-rat practice) starts as one measured to that size; a size that is not
  // positive and finite is refused.
  const auto known = cm.new_rat_params("rat_new", p.size, met);
  EXPECT_EQ(known.c_b, p.c_b);
  EXPECT_EQ(known.t_p, p.t_p);
  for (double bad : {0.0, -1.0, std::nan("")}) EXPECT_THROW(cm.new_rat_params("rat_new", bad, met), std::invalid_argument);
  // A met rat whose T does not fit the model: a clear error.
  met[1].t_b.conservativeResize(cm.N() - 1, 3);
  EXPECT_THROW(cm.new_rat_params("rat_new", frames, met), std::invalid_argument);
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

// New-rat practice: a frame in practice enters the network exactly as it would for a model whose rat had the
// parameters a new rat starts from; the fraction mixes the two; the checkpoint and the trained model hold the met
// rats alone; an interrupted run with practice and a C, T round resumes to the same bytes.
TEST(ModelTrain, new_rat_practice_trains_on_a_new_rats_start_and_keeps_it_out_of_the_checkpoint) {
  auto be = test::vk_backend();
  const Data& x = data();
  const auto& split = x.d.splits.at("D2-a");
  const auto train_frames = model::frames_in(x.all, split.train, true);
  std::set<std::string> names;
  for (const auto& f : train_frames) names.insert(f.individual);
  ASSERT_EQ(names.size(), 2u);
  model::CanonicalModel two = model::build_canonical(x.d, x.all, geom::read_mesh(x.dir + "/canonical.ply"), {names.begin(), names.end()});
  // T as the rounds leave it (moved apart), so a new rat's start differs from either rat's own parameters.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 0.05);
  for (auto& r : two.rats) {
    r.t_p = Eigen::MatrixXd::NullaryExpr(two.K(), 3, [&] { return float(g(rng)); });
    r.t_b = Eigen::MatrixXd::NullaryExpr(two.N(), 3, [&] { return float(0.2 * g(rng)); });
  }
  model::TrainOptions o;
  o.epochs = 1, o.batch = 8, o.ct_every = 0;
  auto run = [&](const model::CanonicalModel& cm, double practice, const std::string& name) {
    auto m = std::make_unique<model::RatBodyFormer>(*be, cm, small_config());
    o.new_rat_practice = practice;
    o.out = test::temp_path(name);
    model::train(*m, m->prepare(train_frames), {}, o);
    return m;
  };
  // Every frame in practice = a plain run of a model whose rats have the new-rat start.
  model::CanonicalModel as_new = two;
  for (auto& r : as_new.rats) r = two.new_rat_params(r.individual, r.size, two.rats);
  ASSERT_GT((as_new.rats[0].t_p - two.rats[0].t_p).cwiseAbs().maxCoeff(), 0.01);
  const auto all_practice = run(two, 1.0, "practice_all.safetensors");
  const auto plain_as_new = run(as_new, 0.0, "plain_as_new.safetensors");
  const auto plain = run(two, 0.0, "plain.safetensors");
  const auto half = run(two, 0.5, "practice_half.safetensors");
  EXPECT_EQ(weights(*all_practice), weights(*plain_as_new));
  EXPECT_NE(weights(*all_practice), weights(*plain));
  EXPECT_NE(weights(*half), weights(*plain));
  EXPECT_NE(weights(*half), weights(*all_practice));
  // The trained model and its checkpoint hold the met rats, with their own parameters.
  for (const auto* m : {all_practice.get(), half.get()}) {
    ASSERT_EQ(m->canonical().rats.size(), 2u);
    EXPECT_EQ(m->canonical().rats[1].t_p, two.rats[1].t_p);
  }
  const auto loaded = model::load_checkpoint(test::temp_path("practice_half.safetensors"), *be);
  ASSERT_EQ(loaded->canonical().rats.size(), 2u);
  EXPECT_EQ(loaded->canonical().rats[0].individual, two.rats[0].individual);
  EXPECT_EQ(loaded->canonical().rats[0].t_b, two.rats[0].t_b);
  EXPECT_EQ(weights(*loaded), weights(*half));

  // With a C, T round between the epochs (the practice start follows the fitted rats), cut and resumed.
  o.epochs = 2, o.ct_every = 1, o.fit.steps = 3, o.new_rat_practice = 0.5;
  o.dataset_dir = x.dir;
  o.calibration = &*x.d.calibration;
  o.out = test::temp_path("practice_whole.safetensors");
  model::RatBodyFormer whole(*be, two, small_config());
  const auto frames = whole.prepare(train_frames);
  model::train(whole, frames, {}, o);
  o.out = test::temp_path("practice_cut.safetensors");
  model::RatBodyFormer cut(*be, two, small_config());
  struct Interrupt {};
  EXPECT_THROW(model::train(cut, frames, {}, o, [](const model::EpochReport& e) {
                 if (e.epoch == 1) throw Interrupt{};  // the round is ahead of the resumed run
               }),
               Interrupt);
  EXPECT_EQ(cut.canonical().rats.size(), 2u) << "an interrupted run leaves the met rats alone too";
  model::RatBodyFormer resumed(*be, two, small_config());
  o.resume = true;
  model::train(resumed, frames, {}, o);
  EXPECT_EQ(weights(resumed), weights(whole));
  EXPECT_EQ(resumed.canonical().rats[1].t_p, whole.canonical().rats[1].t_p);
  EXPECT_NE(whole.canonical().rats[1].t_p, two.rats[1].t_p) << "the round moved T_P";

  // A fraction outside [0, 1]: refused, naming the option.
  o.resume = false;
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    o.new_rat_practice = bad;
    model::RatBodyFormer m(*be, two, small_config());
    EXPECT_NE(test::error_of([&] { model::train(m, frames, {}, o); }).find("new-rat practice"), std::string::npos) << bad;
  }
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
  EXPECT_EQ(resumed.canonical().rats[0].t_b, whole.canonical().rats[0].t_b);
  EXPECT_EQ(resumed.canonical().rats[0].c_p, whole.canonical().rats[0].c_p);
  EXPECT_EQ(resumed.canonical().rats[0].t_p, whole.canonical().rats[0].t_p);
  // The round moved C_P (so the resumed run had to re-solve the initial guesses to match).
  EXPECT_NE(whole.canonical().rats[0].c_p, canonical().rats[0].c_p);

  // Other options than the interrupted run's: refused, naming the file.
  o.lr *= 2;
  model::RatBodyFormer other(*be, canonical(), small_config());
  EXPECT_NE(test::error_of([&] { model::train(other, frames, val, o); }).find("other training options"), std::string::npos);

  // The best model loads back and predicts the same points.
  auto loaded = model::load_checkpoint(test::temp_path("whole.safetensors"), *be);
  model::RatBodyFormer& best = *loaded;
  EXPECT_EQ(best.canonical().N(), whole.canonical().N());
  EXPECT_EQ(best.canonical().point_names, whole.canonical().point_names);
  // Each rat's size, which a new rat's C is scaled from, is kept: read off its keypoints when the model was built.
  ASSERT_EQ(best.canonical().rats.size(), whole.canonical().rats.size());
  for (size_t r = 0; r < best.canonical().rats.size(); ++r) {
    EXPECT_GT(whole.canonical().rats[r].size, 0.5) << whole.canonical().rats[r].individual;
    EXPECT_EQ(best.canonical().rats[r].size, whole.canonical().rats[r].size) << whole.canonical().rats[r].individual;
  }
  const auto a = best.predict_world(best.prepare(data().test));
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a[0].allFinite());
}

// Weight averaging: the model written is the mean of the last epochs' weights when it validates better (or
// with no validation frames); cut after the first averaged epoch, a resumed run sums the same and ends with the
// same bytes.
TEST(ModelTrain, weight_averaging_writes_the_mean_of_the_last_epochs_and_resumes_to_the_same_bytes) {
  auto be = test::vk_backend();
  model::TrainOptions o;
  o.epochs = 4, o.batch = 8, o.ct_every = 0, o.average_epochs = 2;
  o.out = test::temp_path("avg_whole.safetensors");
  model::RatBodyFormer whole(*be, canonical(), small_config());
  const auto frames = whole.prepare(data().train);
  std::vector<std::vector<std::vector<float>>> seen;  // the weights after each epoch
  const auto r = model::train(whole, frames, {}, o, [&](const model::EpochReport&) { seen.push_back(weights(whole)); });
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_TRUE(r.kept_average) << "no validation frames: the average is kept";
  auto written = model::load_checkpoint(o.out, *be);
  const auto w = weights(*written);
  ASSERT_EQ(w.size(), seen[3].size());
  size_t differs_from_last = 0;
  for (size_t i = 0; i < w.size(); ++i)
    for (size_t k = 0; k < w[i].size(); ++k) {
      const float mean = (0.0f + seen[2][i][k] + seen[3][i][k]) / 2.0f;
      ASSERT_FLOAT_EQ(w[i][k], mean) << "parameter " << i << " element " << k;
      differs_from_last += w[i][k] != seen[3][i][k];
    }
  EXPECT_GT(differs_from_last, 100u) << "the average is not the last epoch";

  o.out = test::temp_path("avg_cut.safetensors");
  model::RatBodyFormer cut(*be, canonical(), small_config());
  struct Interrupt {};
  EXPECT_THROW(model::train(cut, frames, {}, o, [](const model::EpochReport& e) {
                 if (e.epoch == 3) throw Interrupt{};  // one epoch of the two averaged is in the checkpoint
               }),
               Interrupt);
  model::RatBodyFormer resumed(*be, canonical(), small_config());
  o.resume = true;
  model::train(resumed, frames, {}, o);
  EXPECT_EQ(weights(*model::load_checkpoint(o.out, *be)), w);

  o.resume = false, o.average_epochs = 5;
  EXPECT_NE(test::error_of([&] { model::train(cut, frames, {}, o); }).find("averaged"), std::string::npos);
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

// The C, T round with C_P, T_P (FitOptions::keypoint_params) on a briefly trained network: its gradient
// against central differences along random directions, and 10 steps that lower L_s + w_p L_p and move C_P
// and T_P; without keypoint_params C_P, T_P stay.
TEST(ModelTrain, ct_round_fits_keypoint_params_through_the_network) {
  auto be = test::vk_backend();
  model::RatBodyFormer m(*be, canonical(), small_config());
  const auto frames = m.prepare(data().train);
  model::TrainOptions o;
  o.epochs = 2, o.batch = 8, o.lr = 2e-3, o.ct_every = 0;
  o.out = test::temp_path("round.safetensors");
  model::train(m, frames, {}, o);  // a network whose output depends on its inputs (an untrained head is zero)
  model::FitOptions fo;
  fo.max_frames = 8, fo.steps = 10;
  const auto set = model::load_fit_set(frames, 0, fo.max_frames, data().dir, *data().d.calibration);
  ASSERT_EQ(set.frames.size(), 8u);
  model::RatParams& rp = m.canonical().rats[0];
  const model::RatParams start = rp;

  // Directional derivatives: (c_P, t_P) and (c_B, t_B) moved separately along random directions.
  model::FitGradient g;
  const auto f0 = model::fit_objective(m, 0, set.frames, set.views, fo, &g);
  EXPECT_GT(f0.total, 0.0);
  const int K = m.canonical().K(), N = m.canonical().N();
  std::srand(7);  // Eigen's Random draws from rand()
  const Eigen::VectorXd ucp = Eigen::VectorXd::Random(K), ucb = Eigen::VectorXd::Random(N);
  const Eigen::MatrixXd utp = Eigen::MatrixXd::Random(K, 3), utb = Eigen::MatrixXd::Random(N, 3);
  // The objective with (c_P, t_P) moved hp and (c_B, t_B) moved hb along those directions.
  auto objective_at = [&](const model::FitOptions& opt, const model::RatParams* anchor, double hp, double hb) {
    rp.c_p = start.c_p + hp * ucp, rp.t_p = start.t_p + hp * utp;
    rp.c_b = start.c_b + hb * ucb, rp.t_b = start.t_b + hb * utb;
    const double v = model::fit_objective(m, 0, set.frames, set.views, opt, nullptr, anchor).total;
    rp = start;
    return v;
  };
  auto at = [&](double hp, double hb) { return objective_at(fo, nullptr, hp, hb); };
  // The objective is far less sensitive to C_P, T_P (through the network only) than to C_B, T_B (x itself):
  // a larger step for the first keeps float noise out, a smaller for the second keeps L_p's curvature out.
  const double hp = 1e-2, hb = 1e-4;
  const double fd_p = (at(hp, 0) - at(-hp, 0)) / (2 * hp), fd_b = (at(0, hb) - at(0, -hb)) / (2 * hb);
  const double an_p = g.c_p.dot(ucp) + (g.t_p.array() * utp.array()).sum();
  const double an_b = g.c_b.dot(ucb) + (g.t_b.array() * utb.array()).sum();
  std::printf("directional derivatives: C_P,T_P analytic %.6g fd %.6g; C_B,T_B analytic %.6g fd %.6g\n", an_p, fd_p,
              an_b, fd_b);
  EXPECT_GT(std::abs(fd_p), 1e-3) << "the objective does not depend on C_P, T_P: the check tests nothing";
  EXPECT_NEAR(an_p, fd_p, 0.02 * std::abs(fd_p));
  EXPECT_NEAR(an_b, fd_b, 0.02 * std::abs(fd_b));

  // The prior R: measured from an anchor away from the parameters, its value and gradient (R is quadratic, so
  // central differences are exact up to rounding).
  {
    model::FitOptions fr = fo;
    fr.weight_prior = 0.05;
    model::RatParams anchor = start;
    anchor.c_b.array() += 0.01, anchor.t_b.array() -= 0.02, anchor.c_p.array() += 0.03, anchor.t_p.array() += 0.01;
    model::FitGradient gr;
    const auto r0 = model::fit_objective(m, 0, set.frames, set.views, fr, &gr, &anchor);
    const double s2 = m.canonical().unit_mm * m.canonical().unit_mm;
    EXPECT_NEAR(r0.prior, s2 * (0.01 * 0.01 + 3 * 0.02 * 0.02 + 0.03 * 0.03 + 3 * 0.01 * 0.01), 1e-9 * r0.prior);
    EXPECT_NEAR(r0.total, f0.total + fr.weight_prior * r0.prior, 1e-9 * r0.total);
    auto at_r = [&](double hp, double hb) { return objective_at(fr, &anchor, hp, hb); };
    const double fr_p = (at_r(hp, 0) - at_r(-hp, 0)) / (2 * hp), fr_b = (at_r(0, hb) - at_r(0, -hb)) / (2 * hb);
    const double ar_p = gr.c_p.dot(ucp) + (gr.t_p.array() * utp.array()).sum();
    const double ar_b = gr.c_b.dot(ucb) + (gr.t_b.array() * utb.array()).sum();
    std::printf("with the prior: C_P,T_P analytic %.6g fd %.6g; C_B,T_B analytic %.6g fd %.6g\n", ar_p, fr_p, ar_b, fr_b);
    EXPECT_GT(std::abs(ar_p - an_p), 0.1 * std::abs(an_p)) << "the prior does not change the gradient: the check tests nothing";
    EXPECT_NEAR(ar_p, fr_p, 0.02 * std::abs(fr_p));
    EXPECT_NEAR(ar_b, fr_b, 0.02 * std::abs(fr_b));
  }

  // The contour term L_c: its value enters the total with its weight, and its gradient matches central differences
  // with its pairs chosen once, at the start (the anchor), as a round chooses them.
  {
    model::FitOptions fc = fo;
    fc.weight_contour = 20;  // large, so that L_c's share of the derivative stands out of the differences' noise
    model::FitGradient gc;
    const auto c0 = model::fit_objective(m, 0, set.frames, set.views, fc, &gc, &start);
    EXPECT_GT(c0.contour, 0.1) << "px²";
    EXPECT_NEAR(c0.total, f0.total + fc.weight_contour * c0.contour, 1e-9 * c0.total);
    auto at_c = [&](double hp, double hb) { return objective_at(fc, &start, hp, hb); };
    const double fc_p = (at_c(hp, 0) - at_c(-hp, 0)) / (2 * hp), fc_b = (at_c(0, hb) - at_c(0, -hb)) / (2 * hb);
    const double ac_p = gc.c_p.dot(ucp) + (gc.t_p.array() * utp.array()).sum();
    const double ac_b = gc.c_b.dot(ucb) + (gc.t_b.array() * utb.array()).sum();
    std::printf("with the contour term: C_P,T_P analytic %.6g fd %.6g; C_B,T_B analytic %.6g fd %.6g\n", ac_p, fc_p, ac_b, fc_b);
    // L_c's own share: the derivative with it minus the one without, analytic against central differences.
    EXPECT_GT(std::abs(fc_b - fd_b), 0.05 * std::abs(fd_b)) << "L_c does not change the objective: the check tests nothing";
    EXPECT_NEAR(ac_b - an_b, fc_b - fd_b, 0.05 * std::abs(fc_b - fd_b));
    EXPECT_NEAR(ac_p, fc_p, 0.02 * std::abs(fc_p));
    EXPECT_NEAR(ac_b, fc_b, 0.02 * std::abs(fc_b));
    // A round with it lowers the whole objective and reports L_c.
    const auto rc = model::fit_rat_params(m, 0, set.frames, set.views, fc);
    EXPECT_NEAR(rc.contour_before, c0.contour, 1e-9 * c0.contour);
    EXPECT_LT(rc.silhouette_after + fc.weight_contour * rc.contour_after + rc.consistency_after,
              0.95 * (rc.silhouette_before + fc.weight_contour * rc.contour_before + rc.consistency_before));
    rp = start;
  }

  // L_s and L_c on some points only (a new rat's round in a guise, new_rat.hpp): every point named is the full
  // objective; half of them another one, whose gradient matches central differences; bad lists are refused.
  {
    model::FitOptions fs = fo;
    fs.weight_contour = 20;
    for (int j = 0; j < N; ++j) fs.points.push_back(j);
    model::FitOptions fc = fo;
    fc.weight_contour = 20;
    const double full = model::fit_objective(m, 0, set.frames, set.views, fc, nullptr, &start).total;
    EXPECT_NEAR(model::fit_objective(m, 0, set.frames, set.views, fs, nullptr, &start).total, full, 1e-12 * full);
    fs.points.clear();
    for (int j = 0; j < N; j += 2) fs.points.push_back(j);
    model::FitGradient gs;
    const auto s0 = model::fit_objective(m, 0, set.frames, set.views, fs, &gs, &start);
    EXPECT_GT(std::abs(s0.total - full), 1e-3 * full) << "half the points: another objective";
    EXPECT_GT(s0.contour, 0.0);
    auto at_s = [&](double hp, double hb) { return objective_at(fs, &start, hp, hb); };
    const double fs_p = (at_s(hp, 0) - at_s(-hp, 0)) / (2 * hp), fs_b = (at_s(0, hb) - at_s(0, -hb)) / (2 * hb);
    const double as_p = gs.c_p.dot(ucp) + (gs.t_p.array() * utp.array()).sum();
    const double as_b = gs.c_b.dot(ucb) + (gs.t_b.array() * utb.array()).sum();
    std::printf("on half the points: C_P,T_P analytic %.6g fd %.6g; C_B,T_B analytic %.6g fd %.6g\n", as_p, fs_p, as_b, fs_b);
    EXPECT_NEAR(as_p, fs_p, 0.02 * std::abs(fs_p));
    EXPECT_NEAR(as_b, fs_b, 0.02 * std::abs(fs_b));
    for (const std::vector<int>& bad : {std::vector<int>{N}, std::vector<int>{-1}, std::vector<int>{1, 1}}) {
      fs.points = bad;
      EXPECT_THROW(model::fit_objective(m, 0, set.frames, set.views, fs, nullptr), std::invalid_argument);
      EXPECT_THROW(model::fit_rat_params(m, 0, set.frames, set.views, fs), std::invalid_argument);
    }
    fs.points = {0};
    fs.keypoint_params = false;
    EXPECT_THROW(model::fit_rat_params(m, 0, set.frames, set.views, fs), std::invalid_argument);
    EXPECT_EQ(rp.c_b, start.c_b) << "a refused round moves nothing";
  }

  // The round.
  const auto rep = model::fit_rat_params(m, 0, set.frames, set.views, fo);
  const double before = rep.silhouette_before + fo.weight_p * rep.consistency_before;
  const double after = rep.silhouette_after + fo.weight_p * rep.consistency_after;
  std::printf("round: L_s %.4f -> %.4f px, L_p %.4f -> %.4f mm\n", rep.silhouette_before, rep.silhouette_after,
              rep.consistency_before, rep.consistency_after);
  EXPECT_NEAR(before, f0.total, 1e-9 * f0.total) << "the report's start is the objective at the start";
  EXPECT_LT(after, 0.95 * before);
  EXPECT_NEAR(after, model::fit_objective(m, 0, set.frames, set.views, fo, nullptr).total, 1e-9 * before);
  EXPECT_GT((rp.c_p - start.c_p).cwiseAbs().maxCoeff(), 1e-3) << "C_P did not move";
  EXPECT_GT((rp.t_p - start.t_p).cwiseAbs().maxCoeff(), 1e-3) << "T_P did not move";
  EXPECT_EQ(rp.c_p, rp.c_p.cast<float>().cast<double>()) << "rounded to float for the checkpoint";

  // The earlier round: C_B, T_B only.
  rp = start;
  fo.keypoint_params = false;
  const auto rep2 = model::fit_rat_params(m, 0, set.frames, set.views, fo);
  EXPECT_LT(rep2.silhouette_after + rep2.consistency_after, rep2.silhouette_before + rep2.consistency_before);
  EXPECT_EQ(rp.c_p, start.c_p);
  EXPECT_EQ(rp.t_p, start.t_p);
  EXPECT_NE(rp.t_b, start.t_b);

  // With a strong prior, each form's round moves the parameters less, and reports the drift it paid for.
  auto round_drift = [&](bool kp, double w, double* r) {
    rp = start;
    model::FitOptions fw = fo;
    fw.keypoint_params = kp, fw.weight_prior = w;
    *r = model::fit_rat_params(m, 0, set.frames, set.views, fw).prior_after;
    const double d = (rp.t_b - start.t_b).norm();
    rp = start;
    return d;
  };
  for (bool kp : {false, true}) {
    double r_free, r_tight;
    const double free = round_drift(kp, 0.0, &r_free), tight = round_drift(kp, 1.0, &r_tight);
    std::printf("keypoint_params %d: t_B moved %.3g without the prior, %.3g with it (R %.3g mm²)\n", kp, free, tight, r_tight);
    EXPECT_LT(tight, 0.5 * free);
    EXPECT_GT(r_tight, 0.0);
  }
}

}  // namespace
}  // namespace ratbody
