// Where on the body each dense point is (include/ratbody/model/point_locations.hpp), on the shipped model's
// canonical side. Its points are the simulator's beads, which `ratbody simulate` names by the region it placed
// them in from their normal in the rig's standing pose (src/sim/individual.cpp: d = dorsal, l = lateral,
// v = ventral): an answer computed independently of point_locations, on a surface in another (rearing) pose.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "ratbody/error.hpp"
#include "ratbody/model/point_locations.hpp"
#include "ratbody/model/shipped_model.hpp"
#include "support/vk_fixture.hpp"

using namespace ratbody;

namespace {

const model::CanonicalModel& shipped() {
  static const model::CanonicalModel cm = [] {
    auto be = test::ref_backend();
    return model::load_shipped_model(*be)->canonical();
  }();
  return cm;
}

// The simulator's region of a bead ("rat_7w/d04" -> 'd').
char region(const std::string& point_name) { return point_name.at(point_name.find('/') + 1); }

bool lateral(model::BodySide s) { return s == model::BodySide::left_lateral || s == model::BodySide::right_lateral; }

int index_of(const std::vector<std::string>& names, const std::string& n) {
  return static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin());
}

}  // namespace

TEST(ModelPointLocations, beads_placed_on_the_back_belly_and_flanks_are_named_so) {
  const auto& cm = shipped();
  const auto locs = model::point_locations(cm);
  ASSERT_EQ(static_cast<int>(locs.size()), cm.N());
  std::map<char, int> total, agree;
  for (int j = 0; j < cm.N(); ++j) {
    const char r = region(cm.point_names[j]);
    ++total[r];
    const auto s = locs[j].side;
    agree[r] += (r == 'd' && s == model::BodySide::dorsal) || (r == 'v' && s == model::BodySide::ventral) || (r == 'l' && lateral(s));
    // Every label says its side, its landmark and the distance.
    EXPECT_EQ(locs[j].label.rfind(model::body_side_name(s) + ", near " + locs[j].landmark + " (", 0), 0u) << locs[j].label;
    EXPECT_GE(locs[j].landmark_mm, 0);
    EXPECT_LT(locs[j].landmark_mm, 150) << cm.point_names[j];
    // The beads are on the trunk: between the tail base and the head along the body.
    EXPECT_GT(locs[j].along_body, -0.1) << cm.point_names[j];
    EXPECT_LT(locs[j].along_body, 1.0) << cm.point_names[j];
    EXPECT_NE(locs[j].label.find("% of the way to the head"), std::string::npos) << locs[j].label;
  }
  ASSERT_GT(total['d'], 50);
  ASSERT_GT(total['v'], 10);
  ASSERT_GT(total['l'], 30);
  // Measured 65/86, 16/16 and 54/55: the 21 dorsal beads that read lateral face 47-67 degrees from the dorsal
  // direction (the simulator's dorsal is within 53 degrees of up, in the rig's standing pose).
  std::printf("beads read as their region: dorsal %d/%d, ventral %d/%d, lateral %d/%d\n", agree['d'], total['d'], agree['v'],
              total['v'], agree['l'], total['l']);
  EXPECT_GE(agree['d'], 0.7 * total['d']);
  EXPECT_GE(agree['v'], 0.9 * total['v']);
  EXPECT_GE(agree['l'], 0.9 * total['l']);
  // Both flanks are used: left and right lateral beads.
  int left = 0, right = 0;
  for (const auto& l : locs) left += l.side == model::BodySide::left_lateral, right += l.side == model::BodySide::right_lateral;
  EXPECT_GT(left, 10);
  EXPECT_GT(right, 10);
}

TEST(ModelPointLocations, a_point_at_the_snout_names_the_nose_and_one_at_an_ear_that_ear) {
  model::CanonicalModel cm = shipped();
  for (const std::string kp : {"nose", "ear_left", "ear_right"}) {
    const int k = index_of(cm.keypoint_names, kp);
    ASSERT_LT(k, cm.K());
    cm.point_places[0] = cm.keypoint_places[k];
    cm.b_tilde.row(0) = cm.p_tilde.row(k);
    const auto loc = model::point_locations(cm)[0];
    EXPECT_EQ(loc.landmark, kp);
    EXPECT_NEAR(loc.landmark_mm, 0, 1e-6);
    EXPECT_NE(loc.label.find("near " + kp + " (0 mm)"), std::string::npos) << loc.label;
  }
  // Along the body: the tail base at 0, the nose ahead of the ears, both near the head's end (1 = the mean of the
  // nose, eyes and ears).
  const auto at = [&](const std::string& kp) {
    const int k = index_of(cm.keypoint_names, kp);
    cm.point_places[0] = cm.keypoint_places[k], cm.b_tilde.row(0) = cm.p_tilde.row(k);
    return model::point_locations(cm)[0].along_body;
  };
  EXPECT_NEAR(at("tail_base"), 0, 1e-9);
  EXPECT_GT(at("nose"), at("ear_left"));
  EXPECT_GT(at("ear_left"), 0.7);
  EXPECT_GT(at("nose"), 1.0);
  // The left ear is on the left of the body, the right ear on the right (whatever the normal says of its face,
  // an ear's place is not dorsal-ventral only by chance: check the sagittal side only where it reads lateral).
  const int el = index_of(cm.keypoint_names, "ear_left"), er = index_of(cm.keypoint_names, "ear_right");
  cm.point_places[0] = cm.keypoint_places[el], cm.b_tilde.row(0) = cm.p_tilde.row(el);
  cm.point_places[1] = cm.keypoint_places[er], cm.b_tilde.row(1) = cm.p_tilde.row(er);
  const auto locs = model::point_locations(cm);
  if (lateral(locs[0].side)) EXPECT_EQ(locs[0].side, model::BodySide::left_lateral);
  if (lateral(locs[1].side)) EXPECT_EQ(locs[1].side, model::BodySide::right_lateral);
}

TEST(ModelPointLocations, the_surface_wound_inwards_gives_the_same_sides) {
  model::CanonicalModel cm = shipped();
  const auto before = model::point_locations(cm);
  cm.surface.F.col(1).swap(cm.surface.F.col(2));  // every triangle turned over: normals point in
  for (auto& p : cm.point_places) std::swap(p.bary[1], p.bary[2]);
  const auto after = model::point_locations(cm);
  for (int j = 0; j < cm.N(); ++j) EXPECT_EQ(before[j].side, after[j].side) << cm.point_names[j];
}

TEST(ModelPointLocations, a_model_with_no_keypoints_is_refused_naming_them) {
  model::CanonicalModel cm = shipped();
  cm.keypoint_names.clear(), cm.keypoint_places.clear(), cm.p_tilde.resize(0, 3);
  try {
    model::point_locations(cm);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no keypoints"), std::string::npos) << e.what();
  }
  // Keypoints that give no axis (neither head and tail_base nor a left/right pair).
  model::CanonicalModel only_paws = shipped();
  only_paws.keypoint_names = {"paw_front_left", "paw_front_right", "paw_back_left"};
  only_paws.p_tilde = only_paws.p_tilde.topRows(3).eval();
  EXPECT_THROW(model::point_locations(only_paws), InputError);
}
