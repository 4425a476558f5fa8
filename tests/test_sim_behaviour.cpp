// Behaviour sequences: every behaviour appears, joint angles stay in range, the rat stays in the tube and on
// the floor, motion is smooth at 60 Hz, and the reference frame is a rear on the hind feet.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include "sim/behaviour.hpp"
#include "sim/observe.hpp"
#include "sim/seeds.hpp"

using namespace ratbody::sim;

namespace {
struct SimRun {
  Individual ind;
  Sequence seq;
  std::vector<Surface> surfaces;
};

// One 12 s session per rat, generated once per process (each TEST below is its own process under ctest, so
// the properties of a session are checked in one TEST per rat).
const SimRun& run(int age, int frames = 720, std::uint64_t seed = 11) {
  static std::map<std::tuple<int, int, std::uint64_t>, SimRun> cache;
  auto key = std::make_tuple(age, frames, seed);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  SimRun r{make_individual(age, paper_marker_count(age), seed == 11 ? 5 : seed), {}, {}};
  SequenceOptions o;
  o.frames = frames;
  o.seed = seed;
  r.seq = make_sequence(r.ind, o);
  for (const auto& f : r.seq.frames) r.surfaces.push_back(pose_surface(r.ind, f.pose, f.t));
  return cache.emplace(key, std::move(r)).first->second;
}

// Skin vertices that move with a paw (their strongest bone is the hand/finger or foot/toe of that side):
// front left, front right, back left, back right.
std::vector<int> paw_vertices(const Individual& ind, int foot) {
  const char* names[4][2] = {{"hand_L", "finger_L"}, {"hand_R", "finger_R"}, {"foot_L", "toe_L"}, {"foot_R", "toe_R"}};
  std::vector<int> out;
  for (size_t v = 0; v < ind.rig.skin.vertices.size(); ++v) {
    const auto& w = ind.rig.skin.weights[v];
    auto top = std::max_element(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    const std::string& body = ind.rig.skin.bone_body[top->first];
    if (body == names[foot][0] || body == names[foot][1]) out.push_back(static_cast<int>(v));
  }
  return out;
}
void every_behaviour_appears(int age) {
  std::set<std::string> seen;
  for (const auto& f : run(age).seq.frames) seen.insert(behaviour_name(f.behaviour));
  EXPECT_EQ(seen, (std::set<std::string>{"walk", "rear", "groom", "stretch", "sniff"}));
}

void joint_angles_stay_in_their_ranges(int age, int frames = 720, std::uint64_t seed = 11) {
  {
    const SimRun& r = run(age, frames, seed);
    for (const auto& f : r.seq.frames)
      for (size_t j = 0; j < f.pose.q.size(); ++j) {
        const auto& jt = r.ind.rig.skeleton.joints[j];
        ASSERT_GE(f.pose.q[j], jt.lo - 1e-12) << jt.name;
        ASSERT_LE(f.pose.q[j], jt.hi + 1e-12) << jt.name;
      }
  }
}

void the_rat_stays_in_the_tube_and_on_the_floor(int age, int frames = 720, std::uint64_t seed = 11) {
  {
    const SimRun& r = run(age, frames, seed);
    int inside = 0;
    double worst = 0;
    for (size_t f = 0; f < r.surfaces.size(); ++f) {
      double rmax = 0, zbody = 1e9, ztail = 1e9;
      const auto& v = r.surfaces[f].vertices;
      for (size_t i = 0; i < v.size(); ++i) {
        rmax = std::max(rmax, std::hypot(v[i].x(), v[i].y()));
        bool tail = r.ind.rig.skin.bone_body[r.ind.rig.skin.weights[i][0].first].rfind("vertebra_C", 0) == 0 &&
                    r.ind.shape.trunk_weight[i] == 0;
        (tail ? ztail : zbody) = std::min(tail ? ztail : zbody, v[i].z());
      }
      inside += rmax < 150.0;  // the skin's widest point inside the 300 mm tube's wall
      worst = std::max(worst, rmax);
      // The body stands on the floor (fur and breathing move it a little); the tail lies on it or above it.
      ASSERT_GT(zbody, -1.5) << "age " << age << " frame " << f;
      ASSERT_LT(std::min(zbody, ztail), 1.5) << "age " << age << " frame " << f;  // resting on something
      ASSERT_GT(ztail, -1.5) << "age " << age << " frame " << f;
    }
    // Every skin point inside the 300 mm tube in every frame.
    EXPECT_EQ(inside, static_cast<int>(r.surfaces.size())) << "age " << age << " seed " << seed << ", worst " << worst << " mm";
  }
}

void feet_rest_on_the_floor(int age) {
  // Measured at each paw's lowest skin point (the keypoint sits on the paw a few mm above the sole, and more
  // where the paw is pitched, as in a rear). A paw in a step lifts about 0.04 of the body length.
  {
    const SimRun& r = run(age);
    std::array<std::vector<int>, 4> paws;
    for (int i = 0; i < 4; ++i) paws[i] = paw_vertices(r.ind, i);
    std::array<std::vector<int>, 2> shins;  // lower legs, left and right
    for (size_t k = 0; k < r.ind.rig.skin.vertices.size(); ++k) {
      const auto& w = r.ind.rig.skin.weights[k];
      auto top = std::max_element(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
      const std::string& body = r.ind.rig.skin.bone_body[top->first];
      if (body == "lower_leg_L") shins[0].push_back(static_cast<int>(k));
      if (body == "lower_leg_R") shins[1].push_back(static_cast<int>(k));
    }
    auto lowest_of = [](const std::vector<int>& ids) {
      return [&ids](const std::vector<Eigen::Vector3d>& v) {
        double z = 1e9;
        for (int k : ids) z = std::min(z, v[k].z());
        return z;
      };
    };
    std::array<std::function<double(const std::vector<Eigen::Vector3d>&)>, 2> heel = {lowest_of(shins[0]), lowest_of(shins[1])};
    const auto& kv = keypoint_vertices();
    int walk = 0, walk_planted = 0, planted = 0, lifted = 0;
    for (size_t f = 0; f < r.surfaces.size(); ++f) {
      const auto& v = r.surfaces[f].vertices;
      std::array<double, 4> low;
      for (int i = 0; i < 4; ++i) {
        low[i] = 1e9;
        for (int k : paws[i]) low[i] = std::min(low[i], v[k].z());
      }
      double back = std::min(low[2], low[3]);
      Behaviour b = r.seq.frames[f].behaviour;
      // The hind feet carry the rat in every behaviour: one of them (its paw, or its heel when the rat sits
      // back on it) is on the floor.
      back = std::min({back, heel[0](v), heel[1](v)});
      EXPECT_LT(back, 2.0) << "age " << age << " frame " << f << " " << behaviour_name(b);
      lifted += back >= 2.0;
      planted += back < 2.0;
      // Up on the hind feet (not on the way up, where the gait still fades out): both feet on the floor, or
      // one of them shifting in a step (a paw lifts at most a tenth of the body length).
      if (b == Behaviour::Rear && v[kv[0]].z() > 0.75 * r.ind.length_mm)
        EXPECT_LT(std::max(low[2], low[3]), 0.1 * r.ind.length_mm) << "age " << age << " frame " << f;
      if (b == Behaviour::Walk) walk_planted += std::min(v[kv[5]].z(), v[kv[6]].z()) < 12.0, ++walk;  // a front keypoint low
    }
    EXPECT_EQ(lifted, 0) << "age " << age;
    EXPECT_GT(planted, static_cast<int>(r.surfaces.size()) * 9 / 10) << "age " << age;
    EXPECT_GT(walk_planted, walk * 9 / 10) << "age " << age;  // walking on all fours (swing phases lift a paw)
  }
}

void the_hind_feet_carry_a_rearing_rat(int age, int frames = 720, std::uint64_t seed = 11) {
  // Rearing, the rat stands on its hind paws, never on its tail alone: in every rear frame a hind paw's
  // lowest skin point is within 2 mm of the floor (both, but for one that lifts in a step), and every hind
  // paw in stance is (stance_feet_stay_put_on_the_floor checks those in every behaviour).
  const SimRun& r = run(age, frames, seed);
  const std::vector<int> paws[2] = {paw_vertices(r.ind, 2), paw_vertices(r.ind, 3)};
  for (size_t f = 0; f < r.surfaces.size(); ++f) {
    if (r.seq.frames[f].behaviour != Behaviour::Rear) continue;
    double low[2] = {1e9, 1e9};
    for (int i = 0; i < 2; ++i)
      for (int k : paws[i]) low[i] = std::min(low[i], r.surfaces[f].vertices[k].z());
    EXPECT_LT(std::min(low[0], low[1]), 2.0) << "age " << age << " seed " << seed << " frame " << f;
    for (int i = 0; i < 2; ++i)
      if (r.seq.frames[f].planted[2 + i]) EXPECT_LT(std::abs(low[i]), 2.0) << "age " << age << " seed " << seed << " frame " << f;
  }
}

void stance_feet_stay_put_on_the_floor(int age, int frames = 720, std::uint64_t seed = 11) {
  // In every behaviour a paw in stance bears weight: it does not slide on the floor (its keypoint stays within
  // 3 mm of where the stance began: skin and fur move a little over the bone, a paw on acrylic does not
  // move) and it is on the floor (the paw's lowest skin point within 2 mm of it: fur-scale noise). And the paws
  // that bear weight are in stance most of the time once a behaviour is under way: the hind paws whenever the
  // rat is not walking, the front paws too when it is down on all fours (sniffing, stretching); walking, each
  // paw a good part of a stride (the gait holds a paw down about a third of it).
  const SimRun& r = run(age, frames, seed);
  const auto& kv = keypoint_vertices();
  // Under way: at least half a second (the cross-fade between behaviours) from the frames of another one.
  const int n = static_cast<int>(r.surfaces.size()), fade = 30;
  std::vector<char> under_way(n, 0);
  for (int f = 0; f < n; ++f) {
    bool same = true;
    for (int g = std::max(0, f - fade); g <= std::min(n - 1, f + fade); ++g) same &= r.seq.frames[g].behaviour == r.seq.frames[f].behaviour;
    under_way[f] = same;
  }
  std::map<std::string, std::array<int, 4>> planted, total;
  for (int foot = 0; foot < 4; ++foot) {
    auto paw = paw_vertices(r.ind, foot);
    ASSERT_FALSE(paw.empty());
    Eigen::Vector2d start(0, 0);
    for (int f = 0; f < n; ++f) {
      const std::string b = behaviour_name(r.seq.frames[f].behaviour);
      total[b][foot] += under_way[f];
      if (!r.seq.frames[f].planted[foot]) continue;
      planted[b][foot] += under_way[f];
      const auto& v = r.surfaces[f].vertices;
      if (f == 0 || !r.seq.frames[f - 1].planted[foot]) start = v[kv[5 + foot]].head<2>();
      double slide = (v[kv[5 + foot]].head<2>() - start).norm(), low = 1e9;
      for (int i : paw) low = std::min(low, v[i].z());
      ASSERT_LE(slide, 3.0) << "age " << age << " seed " << seed << " frame " << f << " " << b << " paw " << foot;
      ASSERT_LE(std::abs(low), 2.0) << "age " << age << " seed " << seed << " frame " << f << " " << b << " paw " << foot;
    }
  }
  for (const auto& [b, count] : total)
    for (int foot = 0; foot < 4; ++foot) {
      if (count[foot] < 30) continue;  // too little of it to say
      double share = double(planted[b][foot]) / count[foot];
      if (std::getenv("RATBODY_PRINT_FEET"))
        std::printf("age %d seed %d %s paw %d: planted in %.0f %% of %d frames\n", age, int(seed), b.c_str(), foot, 100 * share, count[foot]);
      bool hind = foot >= 2;
      if (b == "walk") EXPECT_GT(share, 0.2) << "age " << age << " seed " << seed << " walk paw " << foot;
      // Not walking, a paw steps now and then (0.15 s) as the body carries it off: at most one step in 0.6 s.
      // (Stretching, the front legs reach forward and do not always reach the floor: not asked of them.)
      else if (hind || b == "sniff") EXPECT_GE(share, 0.75) << "age " << age << " seed " << seed << " " << b << " paw " << foot;
    }
}

// Vertebrae beyond a share of the tail's length (along the tail in the rest pose), base to tip.
std::vector<int> tail_beyond(const Individual& ind, double share) {
  const auto& sk = ind.rig.skeleton;
  Pose rest;
  rest.q.assign(sk.joints.size(), 0.0);
  auto w = forward_kinematics(sk, rest);
  std::vector<int> chain;
  for (size_t b = 0; b < sk.bodies.size(); ++b)
    if (sk.bodies[b].name.rfind("vertebra_C", 0) == 0) chain.push_back(static_cast<int>(b));
  std::vector<double> s(chain.size(), 0.0);
  for (size_t k = 1; k < chain.size(); ++k) s[k] = s[k - 1] + (w[chain[k]].translation() - w[chain[k - 1]].translation()).norm();
  std::vector<int> out;
  for (size_t k = 0; k < chain.size(); ++k)
    if (s[k] >= share * s.back()) out.push_back(chain[k]);
  return out;
}

void the_tail_lies_on_the_floor(int age, int frames = 720, std::uint64_t seed = 11) {
  // A rat's tail lies on the floor and rises only near its base. The model's tail base stands 60-100 mm high
  // (its pelvis height) and its caudal joints bend 15 degrees at most, so about half the tail carries it down:
  // beyond 60 % of its length every vertebra is within 15 mm of the floor in 95 % of frames, and beyond half
  // of it no vertebra is ever above 40 mm (a tail stood up the tube's wall reached 219 mm).
  const SimRun& r = run(age, frames, seed);
  auto far = tail_beyond(r.ind, 0.6), half = tail_beyond(r.ind, 0.5);
  ASSERT_GT(far.size(), 5u);
  int low = 0;
  double highest = 0;
  for (size_t f = 0; f < r.surfaces.size(); ++f) {
    double zf = 0, zh = 0;
    for (int b : far) zf = std::max(zf, r.surfaces[f].bodies[b].translation().z());
    for (int b : half) zh = std::max(zh, r.surfaces[f].bodies[b].translation().z());
    low += zf <= 15.0;
    highest = std::max(highest, zh);
  }
  EXPECT_GE(low, static_cast<int>(0.95 * r.surfaces.size())) << "age " << age << " seed " << seed;
  EXPECT_LE(highest, 40.0) << "age " << age << " seed " << seed;
  if (std::getenv("RATBODY_PRINT_TAIL"))
    std::printf("age %d seed %d: far tail within 15 mm in %d of %zu frames; half tail at most %.1f mm\n", age, int(seed), low,
                r.surfaces.size(), highest);
}

void motion_is_smooth_at_60hz(int age) {
  const SimRun& r = run(age);
  double vmax = 0, amax = 0;
  std::string where_v, where_a;
  for (size_t f = 2; f < r.surfaces.size(); ++f) {
    for (size_t i = 0; i < keypoint_vertices().size(); ++i) {
      int k = keypoint_vertices()[i];
      Eigen::Vector3d a = r.surfaces[f - 2].vertices[k], b = r.surfaces[f - 1].vertices[k], c = r.surfaces[f].vertices[k];
      std::string here = keypoint_names()[i] + " frame " + std::to_string(f) + " " + behaviour_name(r.seq.frames[f].behaviour);
      if ((c - b).norm() > vmax) vmax = (c - b).norm(), where_v = here;
      if ((c - 2 * b + a).norm() > amax) amax = (c - 2 * b + a).norm(), where_a = here;
    }
  }
  // mm per frame: a swinging paw reaches ~1 m/s; the root is shifted off the tube wall by a smoothed shift.
  EXPECT_LT(vmax, 30.0) << where_v;
  EXPECT_LT(amax, 25.0) << where_a;
}

void the_reference_frame_is_a_rear_on_the_hind_feet(int age) {
  const SimRun& r = run(age);
  int f = r.seq.reference_frame;
  ASSERT_GE(f, 0);
  EXPECT_EQ(r.seq.frames[f].behaviour, Behaviour::Rear);
  const auto& v = r.surfaces[f].vertices;
  const auto& kv = keypoint_vertices();
  EXPECT_GT(v[kv[0]].z(), 0.6 * r.ind.length_mm);       // nose high up
  for (int foot : {2, 3}) {  // on the hind feet: each paw's lowest skin point on the floor
    double low = 1e9;
    for (int k : paw_vertices(r.ind, foot)) low = std::min(low, v[k].z());
    EXPECT_LT(low, 2.0) << "paw " << foot;
  }
  EXPECT_GT(std::min(v[kv[5]].z(), v[kv[6]].z()), 30.0);  // front paws off the floor
}

}  // namespace

TEST(SimBehaviour, SessionOf7WeekRat) {
  every_behaviour_appears(7);
  joint_angles_stay_in_their_ranges(7);
  the_rat_stays_in_the_tube_and_on_the_floor(7);
  feet_rest_on_the_floor(7);
  the_hind_feet_carry_a_rearing_rat(7);
  stance_feet_stay_put_on_the_floor(7);
  the_tail_lies_on_the_floor(7);
  motion_is_smooth_at_60hz(7);
  the_reference_frame_is_a_rear_on_the_hind_feet(7);
}

TEST(SimBehaviour, SessionOf11WeekRat) {
  every_behaviour_appears(11);
  joint_angles_stay_in_their_ranges(11);
  the_rat_stays_in_the_tube_and_on_the_floor(11);
  feet_rest_on_the_floor(11);
  the_hind_feet_carry_a_rearing_rat(11);
  stance_feet_stay_put_on_the_floor(11);
  the_tail_lies_on_the_floor(11);
  motion_is_smooth_at_60hz(11);
  the_reference_frame_is_a_rear_on_the_hind_feet(11);
}

// Every age, two seeds each, and one long session of the oldest rat (240 mm and a tail as long: the least
// room): in the tube, the tail on the floor, the feet put (a rearing rat on its hind paws), the joints in range.
TEST(SimBehaviour, EveryAgeStaysInTheTube) {
  for (int age : {5, 7, 9, 11, 14})
    for (std::uint64_t seed : {21u, 22u}) {
      the_rat_stays_in_the_tube_and_on_the_floor(age, 480, seed);
      the_tail_lies_on_the_floor(age, 480, seed);
      stance_feet_stay_put_on_the_floor(age, 480, seed);
      the_hind_feet_carry_a_rearing_rat(age, 480, seed);
      joint_angles_stay_in_their_ranges(age, 480, seed);
    }
  the_rat_stays_in_the_tube_and_on_the_floor(14, 1200, 23);
  the_tail_lies_on_the_floor(14, 1200, 23);
  the_hind_feet_carry_a_rearing_rat(14, 1200, 23);
  joint_angles_stay_in_their_ranges(14, 1200, 23);
}

// The paper preset's 7 w session (its seeds, 4400 frames): the opening walk bows the neck one way, and a
// session must hold that pose again later, in the parts D1-a trains on. Before the curl followed the turn,
// the first curl's side held from frame 300 on, and D1-a's test part was the only place with this pose.
TEST(SimBehaviour, TheOpeningWalksBowRecursLaterInTheSession) {
  const int age = 7;
  Individual ind = make_individual(age, paper_marker_count(age), mix_seed(1, kSeedIndividual + age));
  SequenceOptions o;
  o.frames = 4400;
  o.seed = mix_seed(1, kSeedBehaviour + age);
  Sequence seq = make_sequence(ind, o);
  const int neck = ind.rig.skeleton.joint("vertebra_cervical_1_bend");
  ASSERT_GE(neck, 0);
  double opening = 0;
  int n = 0;
  for (; n < o.frames && seq.frames[n].behaviour == Behaviour::Walk; ++n) opening += seq.frames[n].pose.q[neck];
  ASSERT_GT(n, 60);
  opening /= n;
  ASSERT_GT(std::abs(opening), 0.3) << "the opening walk no longer bows: this test needs another pose";
  int again = 0, later = 0;
  for (int f = o.frames / 6; f < o.frames; ++f, ++later)  // after D1-a's test and validation parts
    if (seq.frames[f].pose.q[neck] * opening > 0 && std::abs(seq.frames[f].pose.q[neck]) >= 0.8 * std::abs(opening)) ++again;
  std::printf("opening walk: %d frames, neck bend %.3f; later frames bowed as far that way: %d of %d\n", n, opening, again, later);
  EXPECT_GE(again, later / 50);
}

TEST(SimBehaviour, SameSeedSameSequence) {
  Individual ind = make_individual(7, 58, 5);
  SequenceOptions o;
  o.frames = 90;
  o.seed = 3;
  Sequence a = make_sequence(ind, o), b = make_sequence(ind, o);
  o.seed = 4;
  Sequence c = make_sequence(ind, o);
  bool differs = false;
  for (int f = 0; f < o.frames; ++f) {
    EXPECT_EQ(a.frames[f].pose.q, b.frames[f].pose.q);
    EXPECT_TRUE(a.frames[f].pose.root.matrix() == b.frames[f].pose.root.matrix());
    differs |= a.frames[f].pose.q != c.frames[f].pose.q;
  }
  EXPECT_TRUE(differs);
}

TEST(SimBehaviour, MarkersAreSeenAndTriangulatedWithAboutOneMillimetreError) {
  const SimRun& r = run(7, 240);
  auto cams = ratdome_cameras(160, 120);
  std::mt19937_64 rng(9);
  ObserveOptions oo;
  double err = 0;
  int n = 0, seen = 0, total = 0;
  for (int f = 0; f < 240; f += 20) {
    FrameObservation o = observe(r.ind, r.surfaces[f], cams, oo, rng);
    for (size_t m = 0; m < r.ind.markers.size(); ++m) {
      ++total;
      if (o.marker_cameras[m] >= 2) ++seen, err += (o.marker_measured[m] - o.marker_truth[m]).norm(), ++n;
      // In front of the camera: a camera that sees a bead faces it.
      for (size_t c = 0; c < cams.size(); ++c)
        if (o.marker_seen[c][m]) EXPECT_GT(marker_normal(r.ind.markers[m], r.ind, r.surfaces[f].vertices).dot(cams[c].centre() - o.marker_truth[m]), 0);
    }
    // The mask holds the rat: some pixels on, most off.
    int on = 0;
    for (auto px : o.views[0].mask) on += px != 0;
    EXPECT_GT(on, 20);
    EXPECT_LT(on, 160 * 120 / 2);
  }
  EXPECT_GT(seen, total / 2);  // most beads are seen by two cameras or more
  EXPECT_LT(seen, total);      // and some are hidden (ventral beads, under the body)
  EXPECT_NEAR(err / n, 1.0, 0.15);
}

TEST(SimBehaviour, AnOccludedMarkerIsNotSeen) {
  // A camera looking straight up from under the floor sees the belly, never a dorsal bead.
  const SimRun& r = run(7, 1);
  Camera c = ratdome_cameras(320, 240)[0];
  Eigen::Vector3d eye(0, 0, -400);
  c.R << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // looking along +z
  c.t = -c.R * eye;
  std::mt19937_64 rng(1);
  FrameObservation o = observe(r.ind, r.surfaces[0], {c}, ObserveOptions{}, rng);
  for (size_t m = 0; m < r.ind.markers.size(); ++m)
    if (r.ind.markers[m].id[0] == 'd') EXPECT_FALSE(o.marker_seen[0][m]) << r.ind.markers[m].id;
}
