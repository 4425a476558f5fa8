#include "sim/behaviour.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>

#include "sim/enclosing_circle.hpp"
#include "sim/foot_contact.hpp"
#include "sim/skinning.hpp"
#include "sim/tail_solve.hpp"

namespace ratbody::sim {

const char* behaviour_name(Behaviour b) {
  switch (b) {
    case Behaviour::Walk: return "walk";
    case Behaviour::Rear: return "rear";
    case Behaviour::Groom: return "groom";
    case Behaviour::Stretch: return "stretch";
    case Behaviour::Sniff: return "sniff";
  }
  return "?";
}

namespace {

constexpr double kFade = 0.45;  // seconds of cross-fade between behaviours
constexpr double kDrapeStep = 0.04;  // radians a caudal joint may turn per frame to drape the tail

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

struct Segment {
  Behaviour b;
  double start, end;  // seconds
  double phase, amp, turn;  // per-segment variation
};

// Named joint targets of one behaviour at local time u (seconds since its start) and global time t.
struct Targets {
  std::map<std::string, double> q;
  double pitch = 0;      // nose-up pitch of the whole body about the hips (radians)
  double speed = 0;      // forward speed, mm/s per 100 mm of body length
  double turn_rate = 0;  // rad/s
  double tail_lift = 0;  // radians spread over the first caudal joints
  void add(const std::string& j, double v) { q[j] += v; }
  // The same target on a left joint and its right mirror ("hip_L_extend" and "hip_R_extend").
  void add_pair(const std::string& left, double v) {
    add(left, v);
    std::string right = left;
    right.replace(right.find("_L"), 2, "_R");
    add(right, v);
  }
};

// extend > 0 straightens and hollows the back; < 0 rounds it (the model's "_extend" joints round it when > 0).
void spine(Targets& T, double extend, double bend, double twist) {
  // The lumbar chain: split like the model's tendons (vertebra_1 60 %, vertebra_4 40 %, ...).
  T.add("vertebra_1_extend", -0.60 * extend);
  T.add("vertebra_4_extend", -0.40 * extend);
  T.add("vertebra_2_bend", 0.66 * bend);
  T.add("vertebra_5_bend", 0.34 * bend);
  T.add("vertebra_3_twist", 0.57 * twist);
  T.add("vertebra_6_twist", 0.43 * twist);
}

// Head pitch > 0 lifts the nose; yaw > 0 turns it to the left.
void neck(Targets& T, double pitch, double yaw, double roll) {
  T.add("vertebra_cervical_5_extend", -0.34 * pitch);
  T.add("vertebra_cervical_2_extend", -0.33 * pitch);
  T.add("vertebra_atlant_extend", -0.33 * pitch);
  T.add("vertebra_cervical_4_bend", 0.5 * yaw);
  T.add("vertebra_cervical_1_bend", 0.5 * yaw);
  T.add("vertebra_cervical_3_twist", 0.5 * roll);
  T.add("vertebra_axis_twist", 0.5 * roll);
}

// Gait phase of a walk at local time u; stride frequency 2.6-3.2 Hz.
double gait_phase(const Segment& s, double u) { return 2 * M_PI * (2.6 + 0.6 * s.amp) * u + s.phase; }

void walk(Targets& T, const Segment& s, double u) {
  double ph = gait_phase(s, u);
  // Trot-like: left fore with right hind, right fore with left hind.
  double a = std::sin(ph), b = std::sin(ph + M_PI);
  // Leg sweeps about as far as the body moves in a stance (at 35 mm/s per 100 mm of body): the contact solve
  // pins stance feet, and a larger sweep would leave the legs far from where the solve holds them.
  T.add("hip_L_extend", 0.18 * b);
  T.add("hip_R_extend", 0.18 * a);
  T.add("knee_L", 0.35 * std::max(0.0, std::cos(ph + M_PI)));
  T.add("knee_R", 0.35 * std::max(0.0, std::cos(ph)));
  // The ankle less straight than it was (0.3): a crouched walk, the hindquarters and the tail base lower.
  T.add("ankle_L", 0.1 + 0.22 * b);
  T.add("ankle_R", 0.1 + 0.22 * a);
  T.add("shoulder_L", 0.16 * a);
  T.add("shoulder_R", 0.16 * b);
  T.add("elbow_L", -0.35 * std::max(0.0, std::cos(ph)));
  T.add("elbow_R", -0.35 * std::max(0.0, std::cos(ph + M_PI)));
  T.add("wrist_L", 0.3 * std::max(0.0, std::cos(ph)));
  T.add("wrist_R", 0.3 * std::max(0.0, std::cos(ph + M_PI)));
  T.turn_rate = s.turn * (0.8 + 0.3 * std::sin(0.7 * u + s.phase));
  T.speed = 35.0;
  spine(T, 0.04 * std::sin(2 * ph), 0.35 * T.turn_rate / 1.5 + 0.05 * std::sin(ph), 0.04 * a);
  neck(T, 0.1 + 0.05 * std::sin(2 * ph), 0.4 * T.turn_rate / 1.5, 0.0);
  T.tail_lift = 0.1;
}

void rear(Targets& T, const Segment& s, double u, double dur) {
  // Up, hold (the reference pose), down: the envelope rises over the first 0.5 s and falls over the last 0.5 s.
  double e = smoothstep(u / 0.5) * smoothstep((dur - u) / 0.5);
  double sway = 0.05 * std::sin(1.3 * u + s.phase);
  T.pitch = e * (1.05 + 0.1 * s.amp);
  spine(T, e * 0.35, sway, 0.0);
  neck(T, e * 0.25 + 0.1 * std::sin(0.9 * u), 0.3 * std::sin(0.6 * u + s.phase), 0.0);
  // The hip short of its range (1.05): the contact solve needs room to keep both hind paws where they stand.
  T.add_pair("hip_L_extend", e * 0.75);
  T.add_pair("knee_L", e * 0.2);
  T.add_pair("ankle_L", e * 0.5);
  T.add_pair("shoulder_L", e * -0.5);
  T.add_pair("elbow_L", e * -0.6);
  T.add_pair("wrist_L", e * 0.8);
  T.tail_lift = e * 1.1;
}

void groom(Targets& T, const Segment& s, double u) {
  // Sit back on the haunches, curl the back, bring the head down and the forepaws to the face in strokes.
  double stroke = std::sin(2 * M_PI * 4.5 * u + s.phase);
  T.pitch = 0.55;
  spine(T, -0.45, 0.15 * std::sin(0.8 * u), 0.1 * std::sin(0.5 * u));
  neck(T, -0.45 + 0.06 * stroke, 0.25 * std::sin(0.7 * u + s.phase), 0.15 * std::sin(0.9 * u));
  // Haunches down: the knee and ankle bent (the model's knee and ankle straighten the leg when positive), so
  // the rump, not stiff hind legs, carries the sitting rat and the tail base comes down to the floor.
  T.add_pair("hip_L_extend", 0.4);
  T.add_pair("knee_L", -0.4);
  T.add_pair("ankle_L", 0.0);
  T.add_pair("shoulder_L", -0.9 + 0.25 * stroke);
  T.add_pair("elbow_L", -1.0 + 0.2 * stroke);
  T.add_pair("wrist_L", 1.2);
  T.tail_lift = 0.5;
}

void stretch(Targets& T, const Segment& s, double u, double dur) {
  // Long and low: the back flattens (the trunk thins), the head reaches forward, hind legs back.
  double e = smoothstep(u / 0.6) * smoothstep((dur - u) / 0.6);
  spine(T, e * 0.6, 0.05 * std::sin(u + s.phase), 0.0);
  neck(T, e * 0.35, 0.1 * std::sin(0.8 * u), 0.0);
  T.add_pair("hip_L_extend", e * 0.8);
  T.add_pair("knee_L", e * -0.4);
  T.add_pair("shoulder_L", e * -0.7);
  T.add_pair("elbow_L", e * 0.4);
  T.speed = 12.0 * e;
  T.tail_lift = 0.15;
}

void sniff(Targets& T, const Segment& s, double u) {
  // Head sweeps side to side and up and down, with the 8 Hz twitch of sniffing on top.
  double sweep = std::sin(2 * M_PI * 0.8 * u + s.phase);
  double twitch = 0.03 * std::sin(2 * M_PI * 8.0 * u);
  T.pitch = 0.15 + 0.1 * std::sin(0.5 * u);
  spine(T, 0.1, 0.25 * sweep, 0.05 * sweep);
  neck(T, 0.3 + 0.2 * std::sin(2 * M_PI * 0.45 * u) + twitch, 0.5 * sweep, 0.1 * sweep);
  T.add("mandible", twitch);
  T.add_pair("hip_L_extend", 0.15);
  T.tail_lift = 0.15;
}

Targets targets(const Segment& s, double t) {
  Targets T;
  double u = t - s.start, dur = s.end - s.start;
  switch (s.b) {
    case Behaviour::Walk: walk(T, s, u); break;
    case Behaviour::Rear: rear(T, s, u, dur); break;
    case Behaviour::Groom: groom(T, s, u); break;
    case Behaviour::Stretch: stretch(T, s, u, dur); break;
    case Behaviour::Sniff: sniff(T, s, u); break;
  }
  return T;
}

std::vector<Segment> schedule(double seconds, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  // Start by walking, rear early so every session holds a reference pose, then a seeded shuffle.
  std::vector<Behaviour> order = {Behaviour::Walk, Behaviour::Rear, Behaviour::Sniff};
  std::vector<Behaviour> pool = {Behaviour::Walk, Behaviour::Groom, Behaviour::Stretch, Behaviour::Sniff, Behaviour::Rear};
  std::vector<Segment> segs;
  double t = 0;
  for (size_t i = 0; t < seconds; ++i) {
    Behaviour b = i < order.size() ? order[i] : pool[std::uniform_int_distribution<size_t>(0, pool.size() - 1)(rng)];
    if (i == 3) b = Behaviour::Groom;
    if (i == 4) b = Behaviour::Stretch;
    double dur = b == Behaviour::Walk ? 1.8 + 1.5 * u(rng) : b == Behaviour::Rear ? 1.8 + 1.2 * u(rng)
                 : b == Behaviour::Stretch ? 1.4 + 0.6 * u(rng) : 1.6 + 1.2 * u(rng);
    double turn = (u(rng) < 0.5 ? -1 : 1) * (0.9 + 0.8 * u(rng));
    segs.push_back({b, t, t + dur, 2 * M_PI * u(rng), u(rng), turn});
    t += dur;
  }
  return segs;
}

// The four passes of make_sequence over a session's frames, and what they share: the rat, its skeleton, which
// skin vertices are tail, the tube's limit, and the per-frame results of pass 1 that the later passes read.
class SequenceBuilder {
 public:
  SequenceBuilder(const Individual& ind, const SequenceOptions& opt)
      : ind_(ind), opt_(opt), sk_(ind.rig.skeleton), nj_(static_cast<int>(sk_.joints.size())), rng_(opt.seed) {
    segs_ = schedule(opt.frames / opt.fps + kFade, rng_);
    // Per-joint slow random drift (sum of two sinusoids), so no two repetitions are identical.
    std::uniform_real_distribution<double> u(0, 1);
    drift_.resize(nj_);
    for (auto& d : drift_) d = {0.2 + 0.5 * u(rng_), 2 * M_PI * u(rng_), 0.7 + 0.9 * u(rng_), 2 * M_PI * u(rng_)};

    for (int j = 0; j < nj_; ++j) {
      const auto& n = sk_.joints[j].name;
      if (n.rfind("vertebra_C", 0) == 0 && n.find("_extend") != std::string::npos) tail_extend_.push_back(j);
      if (n.rfind("vertebra_C", 0) == 0 && n.find("_bend") != std::string::npos) tail_bend_.push_back(j);
    }
    Pose rest;
    rest.q.assign(nj_, 0.0);
    auto rest_world = forward_kinematics(sk_, rest);
    hip_ = rest_world[ind.rig.body("pelvis")].translation();
    centre_ = rest_world[ind.rig.body("vertebra_3")].translation();
    body_scale_ = ind.length_mm / 100.0;

    is_tail_ = tail_vertices(ind);  // the tail may curl to fit, the body is pushed off the wall
    limit_ = opt.tube_radius_mm - 3.0;  // girth, breathing and fur add a little on top of skinning
    for (size_t b = 0; b < sk_.bodies.size(); ++b)
      if (sk_.bodies[b].name.rfind("vertebra_C", 0) == 0) tail_bodies_.push_back(static_cast<int>(b));
    tail_radius_ = 3.0 * body_scale_ / 2.12;
    lb2_ = sk_.joint("vertebra_2_bend"), lb5_ = sk_.joint("vertebra_5_bend");
    cb4_ = sk_.joint("vertebra_cervical_4_bend"), cb1_ = sk_.joint("vertebra_cervical_1_bend");
    for (int v = 0; v < static_cast<int>(is_tail_.size()); ++v)  // every third vertex and all of the tail
      if (v % 3 == 0 || is_tail_[v]) sample_.push_back(v);
  }

  Sequence build() {
    behaviour_and_root_motion();
    const std::vector<double> curl = curl_to_fit();
    settle_in_the_tube(curl);
    // Pass 4: the feet (see foot_contact.hpp). They come last: a shift of the rat after them would slide them.
    put_feet_on_the_floor(ind_, seq_.frames, ContactInputs{gait_w_, ground_w_, limit_});
    rest_on_the_floor();
    choose_reference_frame();
    return std::move(seq_);
  }

 private:
  // What the behaviours under way ask of one frame, blended by their cross-fade weights.
  struct Blend {
    std::map<std::string, double> q;
    double pitch = 0, speed = 0, turn = 0, lift = 0, upright = 0, walk_w = 0, ph = 0;
    Behaviour dom = Behaviour::Walk;
  };
  struct Extent {
    double zmin = 1e9, body_r = 0, tail_r = 0;
    Eigen::Vector2d body_far = Eigen::Vector2d::Zero(), all_far = Eigen::Vector2d::Zero();
    double all_r = 0;
  };

  std::vector<Eigen::Vector3d> skin(const Pose& pose) const {
    return skin_vertices(ind_.rig.skin, ind_.rig.bone_body, forward_kinematics(sk_, pose));
  }

  // The lowest point of the body, not the tail (it cannot hold the rat up).
  double lowest_body_point(const std::vector<Eigen::Vector3d>& v) const {
    double zbody = 1e9;
    for (size_t i = 0; i < v.size(); ++i)
      if (!is_tail_[i]) zbody = std::min(zbody, v[i].z());
    return zbody;
  }

  Eigen::Isometry3d place(const Eigen::Vector2d& P, double z, double heading, double pitch) const {
    return Eigen::Isometry3d(Eigen::Translation3d(P.x(), P.y(), z) * Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
                             Eigen::Translation3d(-centre_) * Eigen::Translation3d(hip_) *
                             Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()) * Eigen::Translation3d(-hip_));
  }

  Extent extent(const Pose& pose) const {
    auto v = skin(pose);
    Extent e;
    for (size_t i = 0; i < v.size(); ++i) {
      e.zmin = std::min(e.zmin, v[i].z());
      double r = std::hypot(v[i].x(), v[i].y());
      if (r > e.all_r) e.all_r = r, e.all_far = {v[i].x(), v[i].y()};
      if (is_tail_[i]) e.tail_r = std::max(e.tail_r, r);
      else if (r > e.body_r) e.body_r = r, e.body_far = {v[i].x(), v[i].y()};
    }
    return e;
  }

  // Drape the tail on the floor: from its base to its tip, each caudal "_extend" joint takes the value (of 9
  // across its range, the nearest to its own when several do) that keeps the tail's vertebrae, from there
  // on, just above the floor (their lowest at the tail's radius). A uniform lift would curl the tail into a
  // loop; joint by joint it lies down.
  // From the second frame on, each joint moves at most kDrapeStep from where it was the frame before (so
  // the tail does not jump between the 9 values from one frame to the next).
  // `draped`: the previous frame's joints (empty on the first frame); updated.
  void drape_tail(Pose& pose, std::vector<double>& draped) const {
    for (int j : tail_extend_) {
      int from = sk_.joints[j].body;
      const double lo = sk_.joints[j].lo, hi = sk_.joints[j].hi;
      const double was = draped.empty() ? pose.q[j] : draped[j];
      double best = pose.q[j], best_score = 1e18;
      for (int k = 0; k <= 8; ++k) {
        double q = draped.empty() ? lo + (hi - lo) * k / 8.0 : std::clamp(was + kDrapeStep * (k - 4) / 4.0, lo, hi);
        pose.q[j] = q;
        auto world = forward_kinematics(sk_, pose);
        double zmin = 1e9;
        for (int b : tail_bodies_)
          if (b >= from) zmin = std::min(zmin, world[b].translation().z());
        double score = std::abs(zmin - tail_radius_) + 0.5 * std::abs(q - was);
        if (zmin < tail_radius_) score += 10.0 * (tail_radius_ - zmin);  // under the floor is worse than above
        if (score < best_score) best_score = score, best = q;
      }
      pose.q[j] = best;
    }
    draped = pose.q;
  }

  // The behaviour mix at frame f (time t). Cross-fade: each segment's weight rises over kFade at its start and
  // falls over kFade after its end. Marks the first full rear as the reference frame on the way.
  Blend blend(int f, double t, double& best_rear) {
    Blend m;
    double wsum = 0, wmax = 0, walk_best = 0;
    auto weight = [&](const Segment& s) {
      return smoothstep((t - s.start + kFade) / kFade) * smoothstep((s.end + kFade - t) / kFade);
    };
    // How upright the mix is; the gait fades out faster than it cross-fades (no steps while rising).
    double up = 0, all = 0;
    for (const auto& s : segs_) {
      double w = weight(s);
      all += w;
      if (s.b == Behaviour::Rear || s.b == Behaviour::Groom) up += w;
    }
    if (all > 0) up /= all;
    for (const auto& s : segs_) {
      double w = weight(s);
      if (s.b == Behaviour::Walk) w *= (1 - up) * (1 - up);
      if (w <= 0) continue;
      Targets T = targets(s, t);
      for (const auto& [name, v] : T.q) m.q[name] += w * v;
      m.pitch += w * T.pitch, m.speed += w * T.speed, m.turn += w * T.turn_rate, m.lift += w * T.tail_lift, wsum += w;
      if (s.b == Behaviour::Rear || s.b == Behaviour::Groom) m.upright += w;
      if (s.b == Behaviour::Walk) {
        m.walk_w += w;
        if (w > walk_best) walk_best = w, m.ph = gait_phase(s, t - s.start);
      }
      if (w > wmax) wmax = w, m.dom = s.b;
      if (s.b == Behaviour::Rear && w > best_rear && t - s.start > 0.7 && s.end - t > 0.5 && seq_.reference_frame < 0) {
        best_rear = w;
        if (w >= 1.0) seq_.reference_frame = f;
      }
    }
    if (wsum > 0) {
      for (auto& [name, v] : m.q) v /= wsum;
      m.pitch /= wsum, m.speed /= wsum, m.turn /= wsum, m.lift /= wsum, m.upright /= wsum, m.walk_w /= wsum;
    }
    return m;
  }

  // The joints of a blend, with the per-joint drift, the tail's lift and swing, within the joints' ranges.
  std::vector<double> joints(const Blend& m, double t) const {
    std::vector<double> q(nj_, 0.0);
    for (const auto& [name, v] : m.q) {
      int j = sk_.joint(name);
      if (j >= 0) q[j] = v;
    }
    for (int j = 0; j < nj_; ++j) {
      const auto& d = drift_[j];
      q[j] += 0.04 * (std::sin(d[0] * t + d[1]) + std::sin(d[2] * t + d[3])) / 2;
    }
    // Tail: lifted by the first caudal joints (it lies back on the floor when the body pitches up), swinging.
    // The model's caudal "_extend" joints, like the lumbar ones, turn the tail down when positive.
    for (size_t k = 0; k < tail_extend_.size(); ++k)
      q[tail_extend_[k]] += -m.lift * std::exp(-double(k) / 2.5) / 1.6 + 0.02;  // > 0 droops
    for (size_t k = 0; k < tail_bend_.size(); ++k) q[tail_bend_[k]] += 0.06 * std::sin(1.1 * t - 0.5 * k);
    for (int j = 0; j < nj_; ++j)
      if (sk_.joints[j].limited) q[j] = std::clamp(q[j], sk_.joints[j].lo, sk_.joints[j].hi);
    return q;
  }

  // On all fours, level the body so the front paws come down to the hind paws' height (skinning has no
  // contact: without this, a longer hind stance would leave the front paws in the air). Returns the pitch.
  double level_on_all_fours(SequenceFrame& fr, const Eigen::Vector2d& P, double heading, double pitch, double ground) const {
    for (int pass = 0; pass < 2 && ground > 0; ++pass) {
      fr.pose.root = place(P, 0, heading, pitch);
      auto v = skin(fr.pose);
      const auto& kv = keypoint_vertices();
      Eigen::Vector3d front = v[kv[5]].z() < v[kv[6]].z() ? v[kv[5]] : v[kv[6]];
      Eigen::Vector3d back = v[kv[7]].z() < v[kv[8]].z() ? v[kv[7]] : v[kv[8]];
      Eigen::Vector2d d = (front - back).head<2>();
      if (d.norm() < 1.0) break;
      pitch -= ground * std::atan2(front.z() - back.z(), d.norm());
    }
    return pitch;
  }

  // Pass 1: behaviour mix, root motion, the body (not the tail) kept off the wall.
  void behaviour_and_root_motion() {
    std::vector<double> draped;
    std::uniform_real_distribution<double> ang(-M_PI, M_PI);
    Eigen::Vector2d P(0, 0);
    double heading = ang(rng_);
    double best_rear = -1;
    for (int f = 0; f < opt_.frames; ++f) {
      double t = f / opt_.fps;
      const Blend m = blend(f, t, best_rear);
      double pitch = m.pitch;
      SequenceFrame fr;
      fr.t = t;
      fr.behaviour = m.dom;
      fr.pose.q = joints(m, t);

      // Walk round the tube: the body centre stays near the axis, so the rat circles and turns back.
      heading += m.turn / opt_.fps;
      P += Eigen::Vector2d(std::cos(heading), std::sin(heading)) * m.speed * body_scale_ / opt_.fps;
      if (P.norm() > 45.0) P *= 45.0 / P.norm();
      double ground = 1.0 - smoothstep(m.upright / 0.5);  // not while rising onto the hind feet
      pitch = level_on_all_fours(fr, P, heading, pitch, ground);
      for (int pass = 0; pass < 6; ++pass) {
        fr.pose.root = place(P, 0, heading, pitch);
        Extent e = extent(fr.pose);
        if (e.body_r <= limit_) break;
        P -= e.body_far.normalized() * (e.body_r - limit_ + 0.5);
      }
      {  // stand on the floor for a moment and drape the tail there (pass 3 settles the height for good)
        Pose stood = fr.pose;
        stood.root.pretranslate(Eigen::Vector3d(0, 0, -lowest_body_point(skin(stood))));
        drape_tail(stood, draped);
        fr.pose.q = stood.q;
      }
      pitches_.push_back(pitch);
      gait_w_.push_back(m.walk_w), gait_ph_.push_back(m.ph), ground_w_.push_back(ground);
      bases_.push_back(fr.pose.q);
      seq_.frames.push_back(fr);
    }
  }

  // The least rigid shift d (xy) that brings every point within `limit` of the axis: move the points'
  // enclosing circle just inside the tube. False when the circle is wider than the tube (d then centres it).
  static bool fit_shift(const std::vector<Eigen::Vector3d>& v, Eigen::Vector2d& d, double limit, double* radius = nullptr) {
    std::vector<Eigen::Vector2d> xy;
    xy.reserve(v.size());
    for (const auto& p : v) xy.emplace_back(p.x(), p.y());
    Circle c = enclosing_circle(std::move(xy));
    if (radius) *radius = c.radius;
    double room = limit - c.radius;
    if (room < 0) {
      d = -c.centre;
      return false;
    }
    double off = c.centre.norm();
    d = off > room ? Eigen::Vector2d(-c.centre * (1 - room / off)) : Eigen::Vector2d::Zero();
    return true;
  }

  // Curl kappa in [-1, 1]: the tail bends to one side, the back and neck bow the same way (a C in the tube).
  void apply_curl(Pose& pose, const std::vector<double>& base, double kappa, double pitch) const {
    pose.q = base;
    for (int j : tail_bend_) pose.q[j] = base[j] + 0.27 * kappa;
    // Upright (rearing, grooming) a sideways bend of the back would swing a hind foot off the floor: there
    // the tail alone curls.
    double flat = 1.0 - smoothstep(pitch / 0.3);
    for (int j : {lb2_, lb5_}) pose.q[j] = base[j] - 0.5 * flat * kappa;
    for (int j : {cb4_, cb1_}) pose.q[j] = base[j] - 0.45 * flat * kappa;
    for (int j = 0; j < nj_; ++j)
      if (sk_.joints[j].limited) pose.q[j] = std::clamp(pose.q[j], sk_.joints[j].lo, sk_.joints[j].hi);
  }

  std::vector<Eigen::Vector3d> sampled(const Pose& pose) const {
    auto v = skin(pose);
    std::vector<Eigen::Vector3d> out;
    for (int i : sample_) out.push_back(v[i]);
    return out;
  }

  // Pass 2: the curl nearest the previous frame's that lets the rat fit with a small shift, then smoothed.
  // A turning rat bows the way it turns (kappa < 0 bends the back like a left turn), so the search charges a
  // curl against the walk under way or, between walks, against the next one: the curl comes round while the
  // rat is upright, where it bends only the tail. Sniffing and stretching keep the curl they have (changing it
  // on all fours moves the body over planted paws). Without this the first curl's side held for the whole
  // session, and a session's opening walk was the only one bowed the other way.
  std::vector<double> curl_to_fit() {
    std::vector<double> bow_side(opt_.frames, 0.0);  // the sign of kappa that bows with the turn; 0: either
    for (int f = 0; f < opt_.frames; ++f) {
      const Behaviour b = seq_.frames[f].behaviour;
      if (b == Behaviour::Sniff || b == Behaviour::Stretch) continue;
      auto next_walk = std::find_if(segs_.begin(), segs_.end(), [&](const Segment& s) { return s.b == Behaviour::Walk && s.end > seq_.frames[f].t; });
      if (next_walk != segs_.end()) bow_side[f] = next_walk->turn > 0 ? -1.0 : 1.0;
    }
    std::vector<double> kappa(opt_.frames, 0.0);
    double prev = 0;
    for (int f = 0; f < opt_.frames; ++f) {
      Pose pose = seq_.frames[f].pose;
      auto cost = [&](double k) {  // the shift needed; when no shift fits, 1000 + how wide the rat is
        apply_curl(pose, bases_[f], k, pitches_[f]);
        Eigen::Vector2d d;
        double r = 0;
        return fit_shift(sampled(pose), d, limit_, &r) ? d.norm() : 1000.0 + r;
      };
      auto against = [&](double k) { return k * bow_side[f] < 0 ? 0.2 + std::abs(k) : 0.0; };
      double k0 = prev * 0.985;
      double best = k0, best_cost = cost(k0);
      if (best_cost > 8.0) {
        auto score = [&](double k, double c) { return c + 40.0 * std::abs(k - prev) + 60.0 * against(k); };
        for (int i = -5; i <= 5; ++i) {
          double k = std::clamp(prev + 0.2 * i, -1.0, 1.0);
          double c = cost(k);
          // Prefer fitting, then a small shift, then staying close to the previous curl, on the turn's side.
          if (score(k, c) < score(best, best_cost)) best = k, best_cost = c;
        }
      }
      kappa[f] = prev = best;
    }
    // Smooth without losing curl where it is needed: the strongest curl within +-10 frames (with its sign),
    // then a Gaussian over the same window.
    std::vector<double> strongest(opt_.frames, 0.0), smooth(opt_.frames, 0.0);
    for (int f = 0; f < opt_.frames; ++f)
      for (int k = -10; k <= 10; ++k) {
        int g = std::clamp(f + k, 0, opt_.frames - 1);
        if (std::abs(kappa[g]) > std::abs(strongest[f])) strongest[f] = kappa[g];
      }
    for (int f = 0; f < opt_.frames; ++f) {
      double s = 0, w = 0;
      for (int k = -10; k <= 10; ++k) {
        int g = std::clamp(f + k, 0, opt_.frames - 1);
        double wk = std::exp(-k * k / 30.0);
        s += wk * strongest[g], w += wk;
      }
      smooth[f] = s / w;
    }
    return smooth;
  }

  // A rigid shift per frame, smoothed over +-15 frames.
  Eigen::Vector2d smooth_shifts(const std::vector<Eigen::Vector2d>& s, int f) const {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    double wsum = 0;
    for (int k = -15; k <= 15; ++k) {
      int g = std::clamp(f + k, 0, opt_.frames - 1);
      double wk = std::exp(-k * k / 50.0);
      d += wk * s[g], wsum += wk;
    }
    return Eigen::Vector2d(d / wsum);
  }

  std::vector<Eigen::Vector3d> body_points(const Pose& pose) const {
    auto v = skin(pose);
    std::vector<Eigen::Vector3d> out;
    for (size_t i = 0; i < v.size(); ++i)
      if (!is_tail_[i]) out.push_back(v[i]);
    return out;
  }

  // (b) of pass 3: the tail on the floor, curled along the wall where it must (see tail_solve.hpp), frame by
  // frame from the last frame's tail; the behaviour's curl (`wishes`) is what the sideways joints lean to.
  void solve_tails(const TailChain& chain, const std::vector<std::vector<double>>& wishes, int first_iterations) {
    std::vector<std::vector<double>> solved(opt_.frames);
    for (int f = 0; f < opt_.frames; ++f) {
      Pose& pose = seq_.frames[f].pose;
      TailGoal g;
      g.tube_radius = limit_;
      g.wish = &wishes[f];
      if (f > 0) {
        g.prev = &solved[f - 1];
        for (int j : chain.joints) pose.q[j] = solved[f - 1][j];
      }
      if (f > 1) g.prev2 = &solved[f - 2];
      g.iterations = f == 0 ? first_iterations : 10;
      solve_tail(sk_, chain, pose, g);
      solved[f] = pose.q;
    }
  }

  // (c) of pass 3: whatever the tail could not bring in: a rigid shift of the whole rat (smoothed, topped up),
  // and the lowest body point on the floor.
  void shift_in(std::vector<Eigen::Vector2d>& shift) {
    std::fill(shift.begin(), shift.end(), Eigen::Vector2d::Zero());
    for (int f = 0; f < opt_.frames; ++f) fit_shift(skin(seq_.frames[f].pose), shift[f], limit_);
    for (int f = 0; f < opt_.frames; ++f) {
      auto& fr = seq_.frames[f];
      Eigen::Vector2d d = smooth_shifts(shift, f);
      auto v = skin(fr.pose);
      for (auto& p : v) p.head<2>() += d;
      Eigen::Vector2d top;
      fit_shift(v, top, limit_);  // when nothing fits, this centres the rat (it sticks out the least)
      d += top;
      for (auto& p : v) p.head<2>() += top;
      // The body, not the tail, decides the height: the tail cannot hold the rat up.
      fr.pose.root.pretranslate(Eigen::Vector3d(d.x(), d.y(), -lowest_body_point(v)));
    }
  }

  // Pass 3: settle every frame. (a) The body (not the tail) inside the tube: a rigid shift found per frame,
  // smoothed over time, then topped up. (b) The tail lies on the floor and curls along the wall (tail_solve).
  // (c) Whatever the tail could not bring in is a last rigid shift (smoothed, topped up) of the whole rat.
  // (d) The lowest body point goes on the floor.
  void settle_in_the_tube(const std::vector<double>& curl) {
    auto shift_root = [](Pose& pose, const Eigen::Vector2d& d) { pose.root.pretranslate(Eigen::Vector3d(d.x(), d.y(), 0)); };
    const double body_limit = limit_ - 4.0;  // room for the tail to turn along the wall
    std::vector<Eigen::Vector2d> shift(opt_.frames, Eigen::Vector2d::Zero());
    for (int f = 0; f < opt_.frames; ++f) {
      apply_curl(seq_.frames[f].pose, bases_[f], curl[f], pitches_[f]);
      fit_shift(body_points(seq_.frames[f].pose), shift[f], body_limit);
    }
    for (int f = 0; f < opt_.frames; ++f) {
      Pose& pose = seq_.frames[f].pose;
      shift_root(pose, smooth_shifts(shift, f));
      Eigen::Vector2d top;
      fit_shift(body_points(pose), top, body_limit);  // top up what smoothing gave back
      shift_root(pose, top);
    }
    for (auto& fr : seq_.frames) fr.pose.root.pretranslate(Eigen::Vector3d(0, 0, -lowest_body_point(skin(fr.pose))));
    chain_ = make_tail_chain(ind_.rig, is_tail_);
    wishes_.clear();
    for (const auto& fr : seq_.frames) wishes_.push_back(fr.pose.q);
    // Where the tail had no room (a rear at the wall), the shift moved the rat in: the tail is solved again
    // there, from where it was, and what it still lacks shifted once more.
    solve_tails(chain_, wishes_, 60);
    shift_in(shift);
    solve_tails(chain_, wishes_, 10);
    shift_in(shift);
  }

  // Resting on the floor: a body point the legs put under it lifts the rat; a rat that touches it nowhere
  // (paws lifted off at once) comes down until its body or its tail does. Not the plain lowest body point on
  // the floor: that would push the tail, lying on the floor, under it where the paws lifted off.
  void rest_on_the_floor() {
    for (int f = 0; f < opt_.frames; ++f) {
      auto& fr = seq_.frames[f];
      auto v = skin(fr.pose);
      double zbody = 1e9, zall = 1e9, ztail = 1e9;
      for (size_t i = 0; i < v.size(); ++i) {
        zall = std::min(zall, v[i].z());
        (is_tail_[i] ? ztail : zbody) = std::min(is_tail_[i] ? ztail : zbody, v[i].z());
      }
      if (ztail < -1.0 && zbody > -1.0) {
        // The feet brought the rat down onto a hind paw (a straight leg that could not reach the floor): the
        // tail, pushed under the floor, is laid on it again from the frame before's.
        TailGoal g;
        g.tube_radius = limit_;
        g.wish = &wishes_[f];
        if (f > 0) g.prev = &seq_.frames[f - 1].pose.q;
        if (f > 1) g.prev2 = &seq_.frames[f - 2].pose.q;
        g.iterations = 20;
        solve_tail(sk_, chain_, fr.pose, g);
        continue;
      }
      double dz = zbody < 0 ? -zbody : zall > 0 ? -zall : 0.0;
      fr.pose.root.pretranslate(Eigen::Vector3d(0, 0, dz));
    }
  }

  // The reference pose stands on both hind feet: a rear frame near the first full one where neither is in a step.
  void choose_reference_frame() {
    if (seq_.reference_frame >= 0) {
      const int r0 = seq_.reference_frame;
      for (int k = 0; k <= 60; ++k) {
        int cand[2] = {r0 + k, r0 - k};
        bool found = false;
        for (int g : cand)
          if (g >= 0 && g < opt_.frames && seq_.frames[g].behaviour == Behaviour::Rear && seq_.frames[g].planted[2] &&
              seq_.frames[g].planted[3] && std::abs(pitches_[g] - pitches_[r0]) < 0.05) {
            seq_.reference_frame = g, found = true;
            break;
          }
        if (found) break;
      }
    }
    if (seq_.reference_frame < 0) seq_.reference_frame = 0;
  }

  const Individual& ind_;
  const SequenceOptions& opt_;
  const Skeleton& sk_;
  const int nj_;
  std::mt19937_64 rng_;
  std::vector<Segment> segs_;
  std::vector<std::array<double, 4>> drift_;
  std::vector<int> tail_extend_, tail_bend_, tail_bodies_, sample_;
  std::vector<char> is_tail_;
  Eigen::Vector3d hip_, centre_;
  double body_scale_ = 0, limit_ = 0, tail_radius_ = 0;
  int lb2_ = -1, lb5_ = -1, cb4_ = -1, cb1_ = -1;
  // Pass 1's results per frame: the pitch, the walk's weight and phase, the front paws' ground weight, the
  // joints before the curl.
  Sequence seq_;
  std::vector<double> pitches_, gait_w_, gait_ph_, ground_w_;
  std::vector<std::vector<double>> bases_;
  // Pass 3's tail: the chain and each frame's joints before the tail was solved (what it leans to).
  TailChain chain_;
  std::vector<std::vector<double>> wishes_;
};

}  // namespace

Sequence make_sequence(const Individual& ind, const SequenceOptions& opt) { return SequenceBuilder(ind, opt).build(); }

}  // namespace ratbody::sim
