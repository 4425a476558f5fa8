// Behaviour sequences: every behaviour appears, joint angles stay in range, the rat stays in the tube and on
// the floor, motion is smooth at 60 Hz, and the reference frame is a rear on the hind feet.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <tuple>

#include "sim/behaviour.hpp"
#include "sim/observe.hpp"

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
      inside += rmax < 149.5;  // the 300 mm tube, less half a millimetre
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
  // Paw keypoints sit on the paw's skin a few mm above the sole.
  {
    const SimRun& r = run(age);
    const auto& kv = keypoint_vertices();
    int walk = 0, walk_planted = 0, planted = 0;
    for (size_t f = 0; f < r.surfaces.size(); ++f) {
      const auto& v = r.surfaces[f].vertices;
      double front = std::min(v[kv[5]].z(), v[kv[6]].z()), back = std::min(v[kv[7]].z(), v[kv[8]].z());
      Behaviour b = r.seq.frames[f].behaviour;
      // The hind feet carry the rat in every behaviour.
      EXPECT_LT(back, 12.0) << "age " << age << " frame " << f << " " << behaviour_name(b);
      planted += back < 12.0;
      // Up on the hind feet (not on the way up, where the gait still fades out): both feet on the floor.
      if (b == Behaviour::Rear && v[kv[0]].z() > 0.75 * r.ind.length_mm)
        EXPECT_LT(std::max(v[kv[7]].z(), v[kv[8]].z()), 15.0) << "age " << age << " frame " << f;
      if (b == Behaviour::Walk) walk_planted += front < 12.0, ++walk;
    }
    EXPECT_GT(planted, static_cast<int>(r.surfaces.size()) * 9 / 10) << "age " << age;
    EXPECT_GT(walk_planted, walk * 9 / 10) << "age " << age;  // walking on all fours (swing phases lift a paw)
  }
}

void stance_feet_stay_put_on_the_floor(int age) {
  // Walking, a paw in stance is held where it touched down: its keypoint does not slide, and the paw's lowest
  // skin point is on the floor (fur noise and breathing move the skin a little). Late in a stance a leg can
  // run out of reach (a joint at its limit), so the bounds are on most frames and on the worst.
  const SimRun& r = run(age);
  const auto& kv = keypoint_vertices();
  int walk = 0;
  std::vector<double> slides, heights;
  for (size_t f = 0; f < r.surfaces.size(); ++f) walk += r.seq.frames[f].behaviour == Behaviour::Walk;
  for (int foot = 0; foot < 4; ++foot) {
    auto paw = paw_vertices(r.ind, foot);
    ASSERT_FALSE(paw.empty());
    Eigen::Vector2d start(0, 0);
    for (size_t f = 0; f < r.surfaces.size(); ++f) {
      if (!r.seq.frames[f].planted[foot]) continue;
      const auto& v = r.surfaces[f].vertices;
      if (f == 0 || !r.seq.frames[f - 1].planted[foot]) start = v[kv[5 + foot]].head<2>();
      slides.push_back((v[kv[5 + foot]].head<2>() - start).norm());
      double low = 1e9;
      for (int i : paw) low = std::min(low, v[i].z());
      heights.push_back(std::abs(low));
    }
  }
  ASSERT_GT(slides.size(), static_cast<size_t>(walk));  // a walking foot is in stance a third of the time: 4 feet
  auto quantile = [](std::vector<double> x, double q) {
    std::sort(x.begin(), x.end());
    return x[static_cast<size_t>(q * (x.size() - 1))];
  };
  EXPECT_LT(quantile(slides, 0.5), 1.5) << "age " << age;   // mm from where the stance began
  EXPECT_LT(quantile(slides, 0.9), 4.0) << "age " << age;
  EXPECT_LT(quantile(slides, 1.0), 12.0) << "age " << age;
  EXPECT_LT(quantile(heights, 0.95), 1.5) << "age " << age;  // mm off the floor
  EXPECT_LT(quantile(heights, 1.0), 4.0) << "age " << age;
  if (std::getenv("RATBODY_PRINT_FEET"))
    std::printf("age %d: %zu stance paw-frames; slide median %.2f, 90%% %.2f, max %.2f mm; height 95%% %.2f, max %.2f mm\n", age,
                slides.size(), quantile(slides, 0.5), quantile(slides, 0.9), quantile(slides, 1.0), quantile(heights, 0.95),
                quantile(heights, 1.0));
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
  EXPECT_LT(std::max(v[kv[7]].z(), v[kv[8]].z()), 15.0);  // on the hind feet
  EXPECT_GT(std::min(v[kv[5]].z(), v[kv[6]].z()), 30.0);  // front paws off the floor
}

}  // namespace

TEST(SimBehaviour, SessionOf7WeekRat) {
  every_behaviour_appears(7);
  joint_angles_stay_in_their_ranges(7);
  the_rat_stays_in_the_tube_and_on_the_floor(7);
  feet_rest_on_the_floor(7);
  stance_feet_stay_put_on_the_floor(7);
  motion_is_smooth_at_60hz(7);
  the_reference_frame_is_a_rear_on_the_hind_feet(7);
}

TEST(SimBehaviour, SessionOf11WeekRat) {
  every_behaviour_appears(11);
  joint_angles_stay_in_their_ranges(11);
  the_rat_stays_in_the_tube_and_on_the_floor(11);
  feet_rest_on_the_floor(11);
  stance_feet_stay_put_on_the_floor(11);
  motion_is_smooth_at_60hz(11);
  the_reference_frame_is_a_rear_on_the_hind_feet(11);
}

// The youngest, the middle and the oldest rat, two seeds each (the 14 week rat, 240 mm and a tail as long,
// has the least room).
TEST(SimBehaviour, EveryAgeStaysInTheTube) {
  for (int age : {5, 9, 14})
    for (std::uint64_t seed : {21u, 22u}) {
      the_rat_stays_in_the_tube_and_on_the_floor(age, 360, seed);
      joint_angles_stay_in_their_ranges(age, 360, seed);
    }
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
