#include "sim/foot_contact.hpp"

#include <algorithm>
#include <cmath>

#include "sim/skinning.hpp"

namespace ratbody::sim {

namespace {

constexpr double kPitchMm = 3.0;     // the paw's place first, its pitch as near as the leg allows
constexpr int kIkIterations = 20;   // damped least-squares iterations per solve (a nearly straight leg converges slowly)
constexpr int kStepFrames = 9;       // a step the behaviour does not time (0.15 s at 60 Hz)
constexpr double kHoldMm = 1.5;      // a stance paw the leg holds further than this from its place steps
constexpr double kFloorTolMm = 0.25; // a stance paw's lowest point further than this from the floor: solve again
constexpr double kSinkMm = 1.0;      // a body point this far under the floor lifts the rat (less: fur on acrylic)
constexpr double kZfixMm = 3.0;      // at most this much floor height correction
constexpr double kOnFloorMm = 1.0;   // a stance paw is planted when its lowest point is this near the floor

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

struct Foot {
  int paw;                  // keypoint vertex
  std::vector<int> joints;  // the leg joints the solve turns
  std::vector<int> sole;    // skin vertices of the paw (the lowest touches the floor)
  std::vector<int> shin;    // skin vertices of the lower arm or leg (kept above the floor)
  int body = -1;            // the hand or foot: its pitch is kept
  double reach = 0;         // how far the paw's skin reaches from its keypoint (rest pose)
};

std::vector<Foot> make_feet(const Individual& ind) {
  const Skeleton& sk = ind.rig.skeleton;
  const auto& kv = keypoint_vertices();
  // The wrist or ankle last: it keeps the paw's pitch (or the toes would tip into the floor).
  // The shoulder blade too: a front leg in late stance reaches back beyond what the elbow alone allows.
  const std::vector<std::vector<const char*>> leg = {{"scapula_L_extend", "scapula_L_abduct", "shoulder_L", "elbow_L", "wrist_L"},
                                                     {"scapula_R_extend", "scapula_R_abduct", "shoulder_R", "elbow_R", "wrist_R"},
                                                     {"hip_L_abduct", "hip_L_extend", "knee_L", "ankle_L"},
                                                     {"hip_R_abduct", "hip_R_extend", "knee_R", "ankle_R"}};
  const char* paw[4][2] = {{"hand_L", "finger_L"}, {"hand_R", "finger_R"}, {"foot_L", "toe_L"}, {"foot_R", "toe_R"}};
  const char* shin[4] = {"lower_arm_L", "lower_arm_R", "lower_leg_L", "lower_leg_R"};
  std::vector<Foot> feet;
  for (int i = 0; i < 4; ++i) {
    Foot ft;
    ft.paw = kv[5 + i];
    for (const char* n : leg[i])
      if (sk.joint(n) >= 0) ft.joints.push_back(sk.joint(n));
    int b0 = sk.body(paw[i][0]), b1 = sk.body(paw[i][1]), b2 = sk.body(shin[i]);
    ft.body = b0;
    for (size_t v = 0; v < ind.rig.skin.vertices.size(); ++v) {
      const auto& w = ind.rig.skin.weights[v];
      auto top = std::max_element(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
      int b = ind.rig.bone_body[top->first];
      if (b == b0 || b == b1) ft.sole.push_back(static_cast<int>(v));
      if (b == b2) ft.shin.push_back(static_cast<int>(v));
    }
    for (int v : ft.sole) ft.reach = std::max(ft.reach, (ind.rig.skin.vertices[v] - ind.rig.skin.vertices[ft.paw]).norm());
    feet.push_back(ft);
  }
  return feet;
}

enum class Mode { Free, Stance, Swing };

struct PawState {
  Mode mode = Mode::Free;
  Eigen::Vector2d place = Eigen::Vector2d::Zero();  // stance: where the keypoint is held
  Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();  // swing: start and landing (xy)
  double from_height = 0;  // swing: height above the floor at the start
  double lift = 0;         // swing: extra height at mid-swing
  bool gait_lift = false;  // swing: the gait's own lift of the paw instead
  int s0 = 0, s1 = -1;     // swing: frames [s0, s1] (it lands on s1 + 1); free: the fade starts at s0
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // free: where it was minus where the behaviour has it, fading
  double zfix = 0;         // stance: floor height correction (the solved paw's roll moves its lowest point)
  int since = 0;           // stance: the frame it began
};

// The task of a leg: its paw keypoint (mm), its paw's pitch (the z of the hand's or foot's x axis, times
// kPitchMm so that both are in mm), and how far its shin's lowest skin point is under the floor (a bent leg
// must not put its heel or wrist through the floor).
using Task = Eigen::Matrix<double, 5, 1>;

// put_feet_on_the_floor's passes over a session's frames and the state they share: the rat and its feet, where
// each paw would be without contact, which paws bear weight, and each paw's contact state as the frames go by.
class FootContact {
 public:
  FootContact(const Individual& ind, std::vector<SequenceFrame>& frames, const ContactInputs& in)
      : ind_(ind), sk_(ind.rig.skeleton), frames_(frames), in_(in), nf_(static_cast<int>(frames.size())),
        feet_(make_feet(ind)), is_tail_(tail_vertices(ind)),  // the tail cannot hold the rat up
        step_reach_(0.2 * ind.length_mm),                      // the behaviour's paw this far from where it stands: a step
        step_lift_(0.04 * ind.length_mm) {
    unbind_.resize(ind.rig.skin.bind_pos.size());
    for (size_t b = 0; b < unbind_.size(); ++b)
      unbind_[b] = (Eigen::Translation3d(ind.rig.skin.bind_pos[b]) * ind.rig.skin.bind_quat[b]).inverse();
    free_paws();
    weight_bearing();
  }

  void run() {
    const int nj = static_cast<int>(sk_.joints.size());
    std::vector<double> correction(nj, 0.0);  // the last frame's solve minus its behaviour: where this one starts
    for (int f = 0; f < nf_; ++f) {
      Pose& pose = frames_[f].pose;
      const auto world0 = forward_kinematics(sk_, pose);
      const std::vector<double> behaviour_q = pose.q;
      update_paws(f);
      std::array<Task, 4> goal;
      std::array<bool, 4> active{};
      set_goals(f, world0, goal, active);
      for (int i = 0; i < 4; ++i)
        if (active[i])
          for (int j : feet_[i].joints) {
            const auto& jt = sk_.joints[j];
            pose.q[j] = jt.limited ? std::clamp(pose.q[j] + correction[j], jt.lo, jt.hi) : pose.q[j] + correction[j];
          }
      solve_legs(pose, goal, active);
      if (hold_stances(f, pose)) {
        set_goals(f, world0, goal, active);
        solve_legs(pose, goal, active);
      }
      const std::array<bool, 4> slid = slide_hind_paws(f, world0, pose, goal, active);
      lift_out_of_the_floor(pose, goal, active);
      mark_planted(f, pose, slid);
      for (int j = 0; j < nj; ++j) correction[j] = pose.q[j] - behaviour_q[j];
    }
  }

 private:
  Eigen::Vector3d skin_point(int v, const std::vector<Eigen::Isometry3d>& world) const {  // one vertex, skinned
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const auto& [b, w] : ind_.rig.skin.weights[v]) p += w * (world[ind_.rig.bone_body[b]] * (unbind_[b] * ind_.rig.skin.vertices[v]));
    return p;
  }
  double lowest(int i, const std::vector<Eigen::Isometry3d>& world) const {
    double z = 1e9;
    for (int v : feet_[i].sole) z = std::min(z, skin_point(v, world).z());
    return z;
  }

  // Where each paw keypoint would be without contact, and how far above the floor its paw's lowest point is.
  void free_paws() {
    free_paw_.resize(nf_);
    free_lift_.resize(nf_);
    for (int f = 0; f < nf_; ++f) {
      auto world = forward_kinematics(sk_, frames_[f].pose);
      for (int i = 0; i < 4; ++i) free_paw_[f][i] = skin_point(feet_[i].paw, world), free_lift_[f][i] = lowest(i, world);
    }
  }
  double floor_z(int f, int i) const { return free_paw_[f][i].z() - free_lift_[f][i]; }  // the keypoint's height, paw down

  // Which paws bear weight in each frame.
  void weight_bearing() {
    want_.resize(nf_);
    for (int i = 0; i < 4; ++i)
      for (int f = 0; f < nf_; ++f) {
        double lo = 1e9, hi = -1e9;  // the gait's own lift over the stride around f
        for (int g = std::max(0, f - 10); g <= std::min(nf_ - 1, f + 10); ++g)
          lo = std::min(lo, free_lift_[g][i]), hi = std::max(hi, free_lift_[g][i]);
        bool gait_down = free_lift_[f][i] <= lo + 0.3 * (hi - lo);
        want_[f][i] = in_.gait[f] > 0.5 ? gait_down : (i >= 2 || in_.ground[f] > 0.5);
      }
  }

  Eigen::Vector2d inside(int i, Eigen::Vector2d xy) const {  // the whole paw inside the tube
    const double room = in_.tube_radius - feet_[i].reach, r = xy.norm();
    return r > room ? Eigen::Vector2d(xy * (room / r)) : xy;
  }
  void start_swing(PawState& p, int f, int i, const Eigen::Vector3d& at, int last, const Eigen::Vector2d& to, bool gait) const {
    p.mode = Mode::Swing;
    p.from = at.head<2>();
    p.from_height = std::max(0.0, at.z() - floor_z(f, i));
    p.to = inside(i, to);
    p.s0 = f, p.s1 = std::max(f, last);
    p.gait_lift = gait;
    p.lift = gait ? 0.0 : (p.from_height > 1.0 ? 0.0 : step_lift_);
  }
  void step(PawState& p, int f, int i, const Eigen::Vector3d& at) const {  // a step the body makes the paw take
    int land = std::min(nf_ - 1, f + kStepFrames);
    start_swing(p, f, i, at, f + kStepFrames - 1, free_paw_[land][i].head<2>(), false);
  }
  // Walking: the paw lifts at f; it lands where the next stance of the gait holds it (its middle).
  bool gait_swing(PawState& p, int f, int i, const Eigen::Vector3d& at) const {
    int g = f;
    while (g < nf_ && want_[g][i]) ++g;  // a stance cut short: the rest of it too
    while (g < nf_ && !want_[g][i]) ++g;
    if (g >= nf_ || g - f > 40) return false;
    int e = g;
    while (e + 1 < nf_ && want_[e + 1][i] && in_.gait[e + 1] > 0.5) ++e;
    start_swing(p, f, i, at, g - 1, free_paw_[(g + e) / 2][i].head<2>(), true);
    return true;
  }
  void go_free(PawState& p, int f, int i, const Eigen::Vector3d& at) const {
    p.mode = Mode::Free;
    p.s0 = f;
    p.offset = at - free_paw_[std::max(0, f - 1)][i];
  }
  Eigen::Vector3d goal_of(const PawState& p, int f, int i) const {
    switch (p.mode) {
      case Mode::Stance: return {p.place.x(), p.place.y(), floor_z(f, i) + p.zfix};
      case Mode::Swing: {
        double u = (f - p.s0 + 1.0) / (p.s1 - p.s0 + 2.0), s = smoothstep(u);
        Eigen::Vector2d xy = p.from + s * (p.to - p.from);
        double up = p.gait_lift ? free_lift_[f][i] : p.lift;
        return {xy.x(), xy.y(), floor_z(f, i) + (1 - s) * p.from_height + std::sin(M_PI * u) * up};
      }
      case Mode::Free: break;
    }
    return free_paw_[f][i] + (1 - smoothstep(double(f - p.s0) / kStepFrames)) * p.offset;
  }
  Task task(int i, const std::vector<Eigen::Isometry3d>& world) const {
    Task t;
    t.head<3>() = skin_point(feet_[i].paw, world);
    t[3] = kPitchMm * world[feet_[i].body].linear()(2, 0);
    double low = 0;
    for (int v : feet_[i].shin) low = std::min(low, skin_point(v, world).z());
    t[4] = low;
    return t;
  }
  // Damped least squares, the four legs at once (they share no joint): J by forward differences.
  void solve_legs(Pose& pose, const std::array<Task, 4>& goal, const std::array<bool, 4>& active) const {
    for (int it = 0; it < kIkIterations; ++it) {
      auto world = forward_kinematics(sk_, pose);
      std::array<Task, 4> at, err;
      bool any = false;
      for (int i = 0; i < 4; ++i) {
        at[i] = task(i, world);
        err[i] = goal[i] - at[i];
        any |= active[i] && err[i].norm() > 0.02;
      }
      if (!any) break;
      std::array<Eigen::Matrix<double, 5, Eigen::Dynamic>, 4> J;
      for (int i = 0; i < 4; ++i) J[i].resize(5, static_cast<Eigen::Index>(feet_[i].joints.size()));
      for (int k = 0; k < 5; ++k) {
        Pose probe = pose;
        for (int i = 0; i < 4; ++i)
          if (k < static_cast<int>(feet_[i].joints.size())) probe.q[feet_[i].joints[k]] += 1e-4;
        auto w2 = forward_kinematics(sk_, probe);
        for (int i = 0; i < 4; ++i)
          if (k < static_cast<int>(feet_[i].joints.size())) J[i].col(k) = (task(i, w2) - at[i]) / 1e-4;
      }
      for (int i = 0; i < 4; ++i) {
        if (!active[i]) continue;
        const double lambda = 2.0;  // mm: keeps the step small where the leg is nearly straight
        Eigen::VectorXd dq = J[i].transpose() * (J[i] * J[i].transpose() + lambda * lambda * Eigen::Matrix<double, 5, 5>::Identity()).ldlt().solve(err[i]);
        for (int k = 0; k < static_cast<int>(feet_[i].joints.size()); ++k) {
          const auto& jt = sk_.joints[feet_[i].joints[k]];
          double q = pose.q[feet_[i].joints[k]] + std::clamp(dq[k], -0.2, 0.2);
          pose.q[feet_[i].joints[k]] = jt.limited ? std::clamp(q, jt.lo, jt.hi) : q;
        }
      }
    }
  }

  // What each paw does now: stance, swing or free, from what it did and whether it bears weight in frame f.
  void update_paws(int f) {
    for (int i = 0; i < 4; ++i) {
      PawState& p = paw_[i];
      const bool down = want_[f][i];
      if (f == 0) {
        if (down) p.mode = Mode::Stance, p.place = inside(i, free_paw_[0][i].head<2>()), p.zfix = 0, p.since = 0;
        continue;
      }
      const Eigen::Vector3d at = last_at_[i];
      const bool walking = in_.gait[f] > 0.5;
      if (p.mode == Mode::Swing && f > p.s1) {  // landed
        if (down) p.mode = Mode::Stance, p.place = p.to, p.zfix = 0, p.since = f;  // p.to is inside already
        else if (!(walking && gait_swing(p, f, i, at))) go_free(p, f, i, at);
      }
      if (p.mode == Mode::Stance) {
        if (!down) {
          if (!(walking && gait_swing(p, f, i, at))) go_free(p, f, i, at);
        } else if (!walking && in_.ground[f] >= 0.5 && (free_paw_[f][i].head<2>() - p.place).norm() > step_reach_ &&
                   paw_[i ^ 1].mode != Mode::Swing) {
          step(p, f, i, at);  // not both hind (or both front) paws at once: the rat would stand on nothing
        }
      } else if (p.mode == Mode::Free && down) {
        if (free_lift_[f][i] < 1.0 && p.offset.norm() < 1.0) {
          p.mode = Mode::Stance, p.place = inside(i, free_paw_[f][i].head<2>()), p.zfix = 0, p.since = f;
        } else if (walking) {  // land within this stance of the gait, not after it
          int e = f;
          while (e + 1 < nf_ && want_[e + 1][i]) ++e;
          int last = std::max(f, std::min(f + kStepFrames - 1, e - 1));
          start_swing(p, f, i, at, last, free_paw_[std::min(nf_ - 1, last + 1)][i].head<2>(), false);
        } else {
          step(p, f, i, at);
        }
      }
    }
  }

  // The legs' goals in frame f from the paws' states (world0: the behaviour's pose, whose paw pitch is kept).
  void set_goals(int f, const std::vector<Eigen::Isometry3d>& world0, std::array<Task, 4>& goal, std::array<bool, 4>& active) const {
    for (int i = 0; i < 4; ++i) {
      goal[i] = task(i, world0);  // the pitch stays as the behaviour has it
      goal[i][4] = 0;             // the shin above the floor
      goal[i].head<3>() = goal_of(paw_[i], f, i);
      goal[i].head<2>() = inside(i, goal[i].head<2>());
      goal[i].z() = std::max(goal[i].z(), floor_z(f, i) + (paw_[i].mode == Mode::Stance ? paw_[i].zfix : 0.0));  // not into the floor
      active[i] = (goal[i].head<3>() - free_paw_[f][i]).norm() > 0.02;
    }
  }

  // A stance paw its leg could not hold takes a step from here; one held off the floor (its lowest point
  // moved as the leg turned) is solved again with the floor height corrected. True: solve again.
  bool hold_stances(int f, const Pose& pose) {
    bool again = false;
    auto world = forward_kinematics(sk_, pose);
    for (int i = 0; i < 4; ++i) {
      PawState& p = paw_[i];
      if (p.mode != Mode::Stance) continue;
      Eigen::Vector3d at = skin_point(feet_[i].paw, world);
      if ((at.head<2>() - p.place).norm() > kHoldMm && f - p.since <= 1) {
        // Just landed short of where it aimed: it stands where it is now (the frame before was still landing).
        for (int g = p.since; g < f; ++g) frames_[g].planted[i] = false;
        p.place = inside(i, at.head<2>()), p.since = f;
        again = true;
      } else if ((at.head<2>() - p.place).norm() > kHoldMm) {
        // Walking, on to where the gait puts it down next; otherwise a step of its own, once its partner
        // (the other hind or front paw) stands again (till then it is held as near as the leg reaches).
        if (in_.gait[f] <= 0.5 && paw_[i ^ 1].mode == Mode::Swing) continue;
        Eigen::Vector3d from(p.place.x(), p.place.y(), floor_z(f, i));
        if (!(in_.gait[f] > 0.5 && gait_swing(p, f, i, from))) step(p, f, i, from);
        again = true;
        continue;
      }
      double low = lowest(i, world);
      if (std::abs(low) > kFloorTolMm) p.zfix = std::clamp(p.zfix - low, -kZfixMm, kZfixMm), again = true;
    }
    return again;
  }

  // A hind paw left alone in stance while its partner steps, and that its leg cannot hold (the body carried
  // away from it, the leg straight): it slides toward where the behaviour's leg would put it, as far as it
  // must to stay on the floor and at most 0.04 body lengths a frame (not planted while it slides), instead
  // of lifting off and leaving the rat on its tail. Returns which paws slid.
  std::array<bool, 4> slide_hind_paws(int f, const std::vector<Eigen::Isometry3d>& world0, Pose& pose,
                                      std::array<Task, 4>& goal, std::array<bool, 4>& active) {
    std::array<bool, 4> slid{};
    for (int i = 2; i < 4; ++i) {
      PawState& p = paw_[i];
      if (p.mode != Mode::Stance || in_.gait[f] > 0.5 || paw_[i ^ 1].mode != Mode::Swing) continue;
      auto world = forward_kinematics(sk_, pose);
      const Eigen::Vector3d at = skin_point(feet_[i].paw, world);
      if ((at.head<2>() - p.place).norm() <= kHoldMm && lowest(i, world) <= kOnFloorMm) continue;
      const Eigen::Vector2d from = at.head<2>(), to = free_paw_[f][i].head<2>();
      const Eigen::Vector2d keep = p.place;
      const double keep_zfix = p.zfix;
      bool held = false;
      const double gap = (to - from).norm();
      for (double d : {0.01, 0.02, 0.03, 0.04}) {  // body lengths a frame at most: it slides, it does not jump
        const double t = std::min(1.0, d * ind_.length_mm / std::max(gap, 1e-9));
        p.place = inside(i, from + t * (to - from));
        p.zfix = 0;
        set_goals(f, world0, goal, active);
        Pose trial = pose;
        solve_legs(trial, goal, active);
        auto w2 = forward_kinematics(sk_, trial);
        if (std::abs(lowest(i, w2)) <= kOnFloorMm && (skin_point(feet_[i].paw, w2).head<2>() - p.place).norm() <= kHoldMm) {
          pose = trial, held = true;
          break;
        }
      }
      if (held) {
        p.since = f, slid[i] = true;
        continue;
      }
      // Even slid that far the straight leg does not reach the floor: the rat comes down onto the paw (the
      // body stood too high on the partner that now steps; behaviour.cpp lays the tail on the floor again).
      p.place = keep, p.zfix = keep_zfix;
      set_goals(f, world0, goal, active);
      for (int down = 0; down < 3; ++down) {
        const double low = lowest(i, forward_kinematics(sk_, pose));
        if (low <= 0.5 * kOnFloorMm) break;
        pose.root.pretranslate(Eigen::Vector3d(0, 0, -std::min(low, 4.0 * kZfixMm)));
        solve_legs(pose, goal, active);
      }
    }
    return slid;
  }

  // Nothing of the body under the floor (a leg lifted off it, another part is now the lowest): then the rat
  // goes up by as much, and the legs in stance reach down again.
  void lift_out_of_the_floor(Pose& pose, const std::array<Task, 4>& goal, const std::array<bool, 4>& active) const {
    for (int lift = 0; lift < 4; ++lift) {  // the legs reaching down may put another part under: again
      auto v = skin_vertices(ind_.rig.skin, ind_.rig.bone_body, forward_kinematics(sk_, pose));
      double zl = 0;
      for (size_t k = 0; k < v.size(); ++k)
        if (!is_tail_[k]) zl = std::min(zl, v[k].z());
      if (zl >= -kSinkMm) break;
      pose.root.pretranslate(Eigen::Vector3d(0, 0, -zl));
      if (lift < 3) solve_legs(pose, goal, active);  // the last lift stands: the stance paws may then not be down
    }
  }

  // Planted: in stance and where the stance holds it, on the floor (a leg that cannot reach down, the body
  // too high over it, leaves its paw in stance but not on the floor).
  void mark_planted(int f, const Pose& pose, const std::array<bool, 4>& slid) {
    auto world = forward_kinematics(sk_, pose);
    for (int i = 0; i < 4; ++i) {
      last_at_[i] = skin_point(feet_[i].paw, world);
      frames_[f].planted[i] = paw_[i].mode == Mode::Stance && !slid[i] && (last_at_[i].head<2>() - paw_[i].place).norm() <= kHoldMm &&
                              std::abs(lowest(i, world)) <= kOnFloorMm;
    }
  }

  const Individual& ind_;
  const Skeleton& sk_;
  std::vector<SequenceFrame>& frames_;
  const ContactInputs& in_;
  const int nf_;
  const std::vector<Foot> feet_;
  const std::vector<char> is_tail_;
  const double step_reach_, step_lift_;
  std::vector<Eigen::Isometry3d> unbind_;
  std::vector<std::array<Eigen::Vector3d, 4>> free_paw_;
  std::vector<std::array<double, 4>> free_lift_;
  std::vector<std::array<char, 4>> want_;
  std::array<PawState, 4> paw_;
  std::array<Eigen::Vector3d, 4> last_at_;  // where each paw keypoint was in the last frame
};

}  // namespace

void put_feet_on_the_floor(const Individual& ind, std::vector<SequenceFrame>& frames, const ContactInputs& in) {
  if (frames.empty()) return;
  FootContact(ind, frames, in).run();
}

}  // namespace ratbody::sim
