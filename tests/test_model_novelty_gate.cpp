// The novelty gate (include/ratbody/model/ratbodyformer.hpp, NoveltyGate): predict_world applies the network's
// correction of the ridge guess in full to frames near the training poses, not at all beyond the limit (the ridge's
// points, exactly), linearly between; the losses' view (Gating::off) is the ungated network; the limit is the
// validation frames' 0.9 quantile; with an ARAP guess nothing is gated; the gate round-trips through a checkpoint and a damaged one names the field.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "ratbody/error.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/ratbodyformer.hpp"
#include "support/files.hpp"
#include "support/small_dataset.hpp"

namespace ratbody {
namespace {

const test::SmallDataset& small() { return test::small_dataset(); }

// The small preset's canonical side (the alignments take seconds), once per binary.
const model::CanonicalModel& canonical() {
  static const model::CanonicalModel cm = [] {
    std::set<std::string> rats;
    for (const auto& f : small().train) rats.insert(f.individual);
    return model::build_canonical(small().d, small().all, geom::read_mesh(small().dir + "/canonical.ply"), {rats.begin(), rats.end()});
  }();
  return cm;
}

model::ModelConfig small_config() {
  model::ModelConfig c;
  c.network.d = 16, c.network.heads = 2, c.network.hidden = 32, c.network.encoder_layers = 1, c.network.decoder_layers = 1;
  c.arap_iterations = 5;
  return c;
}

// A model with the ridge guess, the gate, and random weights (its head is no longer zero, so the network corrects).
std::unique_ptr<model::RatBodyFormer> gated_model(Backend& be) {
  const auto& x = small();
  auto m = std::make_unique<model::RatBodyFormer>(be, canonical(), small_config());
  m->set_ridge(model::RidgeBaseline::fit(x.d.keypoint_names, model::ridge_frames(x.train, canonical().point_names),
                                         model::ridge_frames(x.val, canonical().point_names)));
  m->set_novelty_gate(model::NoveltyGate::fit(x.d.keypoint_names, x.train, x.val));
  m->apply_novelty_gate(true);
  std::mt19937_64 rng(17);
  std::normal_distribution<float> g(0, 0.05f);
  for (auto& p : m->network().parameters()) {
    std::vector<float> w = be.read(*p.value);
    for (float& v : w) v += g(rng);
    be.write(*p.value, w);
  }
  return m;
}

// The test frames, and copies of some with one paw lifted by `mm` (a pose no training frame has).
std::vector<model::Frame> frames_with_novel_copies(double mm) {
  std::vector<model::Frame> out = small().test;
  const auto& names = small().d.keypoint_names;
  const auto paw = std::find(names.begin(), names.end(), "paw_front_left") - names.begin();
  for (size_t i = 0; i < small().test.size(); i += 5) {
    model::Frame f = small().test[i];
    f.session += " (paw lifted)";
    f.keypoints(paw, 2) += mm;
    out.push_back(f);
  }
  return out;
}

}  // namespace

TEST(NoveltyGate, WeightIsOneUpToTheFullFractionZeroBeyondTheLimitAndLinearBetween) {
  model::NoveltyGate g;
  g.limit_mm = 10, g.full_fraction = 0.8;
  EXPECT_EQ(g.weight(0.0), 1.0);
  EXPECT_EQ(g.weight(8.0), 1.0);
  EXPECT_NEAR(g.weight(9.0), 0.5, 1e-12);
  EXPECT_NEAR(g.weight(9.5), 0.25, 1e-12);
  EXPECT_EQ(g.weight(10.0), 0.0);
  EXPECT_EQ(g.weight(50.0), 0.0);
  EXPECT_EQ(g.weight(std::nullopt), 0.0) << "a frame that cannot be judged gets no correction";
}

// One binary process per test, and each makes the small dataset (~40 s here): the limit, the fade and the
// ARAP-guess case share one.
TEST(NoveltyGate, LimitIsTheValidationQuantileAndPredictionFadesFromTheNetworkToTheRidgeWithNovelty) {
  const auto& x = small();
  const auto fitted = model::NoveltyGate::fit(x.d.keypoint_names, x.train, x.val);
  EXPECT_EQ(fitted.limit_from, "validation frames");
  EXPECT_NEAR(fitted.limit_mm, *model::quantile_of(fitted.novelty.novelty_mm(x.val), 0.9), 1e-12);
  EXPECT_GT(fitted.limit_mm, 0.5) << "validation poses are not the training poses";
  const auto folds = model::NoveltyGate::fit(x.d.keypoint_names, x.train, {});
  EXPECT_EQ(folds.limit_from, "training frames' folds");
  EXPECT_GT(folds.limit_mm, 0.0);
  EXPECT_THROW(model::NoveltyGate::fit({"nose", "paw"}, x.train, x.val), InputError) << "no tail base: no body frame";

  auto be = make_ref_backend();
  auto m = gated_model(*be);
  ASSERT_TRUE(m->gates());
  const auto frames = m->prepare(frames_with_novel_copies(120));
  ASSERT_GT(frames.size(), small().test.size());
  const auto gated = m->predict_world(frames);
  const auto ungated = m->predict_world(frames, 64, model::Gating::off);
  int full = 0, none = 0, between = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    const auto& p = frames[k];
    ASSERT_TRUE(p.novelty_mm.has_value());
    ASSERT_EQ(p.ridge_world.rows(), gated[k].rows());
    const double w = m->novelty_gate()->weight(p.novelty_mm);
    EXPECT_GT((ungated[k] - p.ridge_world).norm(), 1e-3) << "the network corrects the ridge here";
    const Eigen::MatrixXd expected = p.ridge_world + w * (ungated[k] - p.ridge_world);
    EXPECT_LT((gated[k] - expected).cwiseAbs().maxCoeff(), 1e-9) << "frame " << k;
    if (w == 1) {
      ++full;
      EXPECT_EQ(gated[k], ungated[k]);
    } else if (w == 0) {
      ++none;
      EXPECT_EQ(gated[k], p.ridge_world);
    } else {
      ++between;
    }
    if (p.session.find("paw lifted") != std::string::npos) EXPECT_EQ(w, 0.0) << "a paw 120 mm off is beyond any training pose";
  }
  std::printf("frames: %d with the full correction, %d between, %d the ridge's (limit %.2f mm)\n", full, between, none,
              m->novelty_gate()->limit_mm);
  EXPECT_GT(full, 0);
  EXPECT_GE(none, static_cast<int>(small().test.size() / 5));

  // Without a ridge guess there is nothing to fall back on: nothing is gated, but frames still get their novelty.
  m->set_ridge(std::nullopt);
  EXPECT_FALSE(m->gates());
  EXPECT_FALSE(m->can_gate());
  const auto arap_frames = m->prepare(frames_with_novel_copies(120));
  EXPECT_TRUE(arap_frames.back().novelty_mm.has_value());
  EXPECT_EQ(m->predict_world(arap_frames), m->predict_world(arap_frames, 64, model::Gating::off));
}

TEST(NoveltyGate, RoundTripsThroughACheckpointAndADamagedOneNamesTheField) {
  auto be = make_ref_backend();
  auto m = gated_model(*be);
  const std::string path = test::temp_path("gated.safetensors");
  model::save_checkpoint(path, *m);
  auto back = model::load_checkpoint(path, *be);
  ASSERT_TRUE(back->novelty_gate().has_value());
  EXPECT_FALSE(back->gates()) << "applying the gate is the caller's choice, off unless asked";
  back->apply_novelty_gate(true);
  EXPECT_EQ(back->novelty_gate()->limit_mm, m->novelty_gate()->limit_mm);
  EXPECT_EQ(back->novelty_gate()->limit_from, "validation frames");
  EXPECT_EQ(back->novelty_gate()->novelty.reference_frames(), m->novelty_gate()->novelty.reference_frames());
  // The novelty is stored as computed (float poses): the same values; predictions move only by the checkpoint's
  // float rounding of the canonical side (as for any checkpoint), and the loaded model gates by the same rule.
  const auto frames = frames_with_novel_copies(120);
  const auto a = m->prepare(frames), b = back->prepare(frames);
  ASSERT_EQ(a.size(), b.size());
  const auto pa = m->predict_world(a), pb = back->predict_world(b), ub = back->predict_world(b, 64, model::Gating::off);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].novelty_mm, b[k].novelty_mm);
    EXPECT_LT((pa[k] - pb[k]).cwiseAbs().maxCoeff(), 0.05) << "frame " << k;
    const double w = back->novelty_gate()->weight(b[k].novelty_mm);
    EXPECT_LT((pb[k] - (b[k].ridge_world + w * (ub[k] - b[k].ridge_world))).cwiseAbs().maxCoeff(), 1e-9);
  }
  const auto f = io::read_safetensors(path);
  auto damaged = [&](auto change, const std::string& name) {
    auto g = f;
    change(g);
    const std::string p = test::temp_path(name);
    io::write_safetensors(p, g);
    return test::error_of([&] { model::load_checkpoint(p, *be); });
  };
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.tensors.erase("novelty.poses"); }, "n1.st").find("novelty.poses"), std::string::npos);
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.tensors.erase("novelty.observed"); }, "n4.st").find("novelty.observed"), std::string::npos);
  for (const auto& [name, t] : f.tensors)
    for (float v : t.data) ASSERT_TRUE(std::isfinite(v)) << name << ": every tensor of a checkpoint is finite";
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.metadata["novelty_gate"] = R"({"limit_mm": -1, "full_fraction": 0.8, "limit_from": "x"})"; },
                    "n2.st").find("limit_mm must be positive"), std::string::npos);
  EXPECT_NE(damaged([](io::SafetensorsFile& g) { g.metadata["novelty_gate"] = R"({"limit_mm": 3})"; }, "n3.st").find("novelty_gate"),
            std::string::npos);
}

}  // namespace ratbody
