// A rat the model has not met, predicted in its met rats' guises (model/new_rat.hpp): one guise per met rat that
// owns points, holding that rat's C, T at the new rat's size; each owned point is what the network gives in its
// owner's guise, the other points keep the start's prediction, and the model's parameters are left as they were.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/model/new_rat.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/sim/simulate.hpp"
#include "support/files.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {

struct Fixture {
  data::Dataset d;
  std::vector<model::Frame> all, train;
  model::CanonicalModel cm;
};

// The small preset's two rats (7 and 11 weeks), 40 frames each: both carry beads, so both own points.
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    sim::SimulateOptions so;
    so.out = test::temp_path("new_rat_small");
    so.frames = 40;
    sim::simulate(so);
    x.d = data::read_dataset(so.out);
    x.all = model::dataset_frames(x.d);
    x.train = model::frames_in(x.all, x.d.splits.at("D2-a").train, true);
    std::set<std::string> rats;
    for (const auto& fr : x.train) rats.insert(fr.individual);
    x.cm = model::build_canonical(x.d, x.all, geom::read_mesh(so.out + "/canonical.ply"), {rats.begin(), rats.end()});
    return x;
  }();
  return f;
}

// The met rats' C, T moved apart at random, with sizes, as training leaves them.
std::vector<model::RatParams> moved_apart(std::vector<model::RatParams> rats, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  for (auto& r : rats) {
    r.size = 1.0 + 0.1 * g(rng);
    r.c_p = r.c_p.array() * (1 + 0.03 * Eigen::ArrayXd::NullaryExpr(r.c_p.size(), [&] { return g(rng); }));
    r.c_b = r.c_b.array() * (1 + 0.03 * Eigen::ArrayXd::NullaryExpr(r.c_b.size(), [&] { return g(rng); }));
    r.t_p = 0.02 * Eigen::MatrixXd::NullaryExpr(r.t_p.rows(), 3, [&] { return g(rng); });
    r.t_b = 0.02 * Eigen::MatrixXd::NullaryExpr(r.t_b.rows(), 3, [&] { return g(rng); });
    for (auto* x : {&r.c_p, &r.c_b}) *x = x->cast<float>().cast<double>();  // float, as a checkpoint holds them
    for (auto* x : {&r.t_p, &r.t_b}) *x = x->cast<float>().cast<double>();
  }
  return rats;
}

TEST(ModelNewRat, one_guise_per_met_rat_with_points_holds_its_c_and_t_at_the_new_rats_size) {
  const auto& cm = fixture().cm;
  ASSERT_EQ(cm.rats.size(), 2u);
  std::mt19937 rng(3);
  const auto met = moved_apart(cm.rats, rng);
  const double size = 1.37;
  const auto guises = model::new_rat_guises(cm, "rat_new", size, met);
  ASSERT_EQ(guises.size(), 2u);
  std::vector<int> owners(cm.N(), 0);
  for (size_t r = 0; r < 2; ++r) {
    const auto& g = guises[r];
    EXPECT_EQ(g.as, met[r].individual);
    EXPECT_EQ(g.params.individual, "rat_new");
    EXPECT_EQ(g.params.size, size);
    // Its T, and its C scaled from its size to the new rat's, to float.
    EXPECT_EQ(g.params.t_b, met[r].t_b);
    EXPECT_EQ(g.params.t_p, met[r].t_p);
    EXPECT_LT((g.params.c_b - met[r].c_b * (size / met[r].size)).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT((g.params.c_p - met[r].c_p * (size / met[r].size)).cwiseAbs().maxCoeff(), 1e-6);
    const auto mine = cm.points_of(met[r].individual);
    EXPECT_EQ(g.points.size(), size_t(std::count(mine.begin(), mine.end(), true)));
    for (int j : g.points) {
      EXPECT_TRUE(mine[j]) << j;
      ++owners[j];
    }
  }
  for (int j = 0; j < cm.N(); ++j) EXPECT_EQ(owners[j], 1) << cm.point_names[j] << ": every point has one owner";
  EXPECT_TRUE(model::points_in_no_guise(cm.N(), guises).empty());
  // A met rat of unknown size (a checkpoint from before sizes were kept) lends no guise.
  auto unsized = met;
  unsized[1].size = 0;
  const auto one = model::new_rat_guises(cm, "rat_new", size, unsized);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].as, met[0].individual);
  const auto rest = model::points_in_no_guise(cm.N(), one);  // the unsized rat's points, in order
  const auto theirs = cm.points_of(met[1].individual);
  ASSERT_EQ(rest.size(), size_t(std::count(theirs.begin(), theirs.end(), true)));
  for (size_t q = 0; q < rest.size(); ++q) EXPECT_TRUE(theirs[rest[q]]) << rest[q];
  EXPECT_TRUE(std::is_sorted(rest.begin(), rest.end()));
  for (double bad : {0.0, -1.0, std::nan("")})
    EXPECT_THROW(model::new_rat_guises(cm, "rat_new", bad, met), std::invalid_argument) << bad;
}

TEST(ModelNewRat, each_owned_point_is_the_networks_answer_in_its_owners_guise) {
  const auto& fx = fixture();
  auto be = test::vk_backend();
  model::ModelConfig config;
  config.network.d = 16, config.network.heads = 2, config.network.hidden = 32;
  config.network.encoder_layers = config.network.decoder_layers = 1;
  config.arap_iterations = 4;
  model::RatBodyFormer m(*be, fx.cm, config);
  // A network that is not the identity: every weight random (an untrained head is zero, so δ would not depend
  // on T at all).
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0, 0.3f);
  for (auto& p : m.network().parameters()) {
    std::vector<float> v(p.value->size());
    for (auto& x : v) x = g(rng);
    be->write(*p.value, v);
  }
  auto& cm = m.canonical();
  cm.rats = moved_apart(cm.rats, rng);
  const auto met = cm.rats;
  // The new rat: the 7 w rat's frames under another name, beside frames of the 11 w rat, which stay its own.
  std::vector<model::Frame> raw;
  for (const auto& f : fx.train)
    if (raw.size() < 12) {
      raw.push_back(f);
      if (f.individual == met[0].individual) raw.back().individual = "rat_new";
    }
  ASSERT_GT(std::count_if(raw.begin(), raw.end(), [](const model::Frame& f) { return f.individual == "rat_new"; }), 2);
  ASSERT_TRUE(std::any_of(raw.begin(), raw.end(), [](const model::Frame& f) { return f.individual != "rat_new"; }));
  cm.rats.push_back(cm.new_rat_params("rat_new", 1.1, met));
  const int rat = static_cast<int>(cm.rats.size()) - 1;
  const model::RatParams start = cm.rats[rat];
  // The 11 w rat's size unknown: it lends no guise, and its points keep the start's prediction.
  auto lenders = met;
  lenders[1].size = 0;
  const auto guises = model::new_rat_guises(cm, "rat_new", start.size, lenders);
  ASSERT_EQ(guises.size(), 1u);

  const auto prepared = m.prepare(raw);
  const auto at_start = m.predict_world(prepared);
  auto pred = at_start;
  model::predict_in_guises(m, rat, guises, raw, prepared, pred);
  EXPECT_EQ(cm.rats[rat].c_b, start.c_b) << "the new rat's parameters are restored";
  EXPECT_EQ(cm.rats[rat].t_p, start.t_p);
  EXPECT_EQ(cm.rats[rat].individual, "rat_new");

  // What the guise gives: the new rat's frames prepared and predicted with the guise's parameters.
  cm.rats[rat] = guises[0].params;
  const auto in_guise_prepared = m.prepare(raw);
  const auto in_guise = m.predict_world(in_guise_prepared);
  cm.rats[rat] = start;
  std::vector<bool> lent(cm.N(), false);
  for (int j : guises[0].points) lent[j] = true;
  double moved = 0;
  for (size_t k = 0; k < prepared.size(); ++k) {
    for (int j = 0; j < cm.N(); ++j) {
      const bool guised = prepared[k].rat == rat && lent[j];
      const Eigen::RowVector3d want = guised ? in_guise[k].row(j) : at_start[k].row(j);
      EXPECT_EQ(pred[k].row(j), want) << prepared[k].individual << " frame " << prepared[k].frame << " point " << j;
      if (guised) moved = std::max(moved, (pred[k].row(j) - at_start[k].row(j)).norm());
    }
  }
  EXPECT_GT(moved, 0.1) << "mm: the guise is another input than the start";

  // Bad calls are refused and change nothing.
  auto copy = pred;
  EXPECT_THROW(model::predict_in_guises(m, rat + 1, guises, raw, prepared, copy), std::invalid_argument);
  copy.pop_back();
  EXPECT_THROW(model::predict_in_guises(m, rat, guises, raw, prepared, copy), std::invalid_argument);
  EXPECT_EQ(cm.rats[rat].c_b, start.c_b);
}

}  // namespace
}  // namespace ratbody
