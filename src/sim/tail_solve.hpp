// The tail on the floor and inside the tube. The model's tail is one chain of 30 caudal bodies with 24 hinge
// joints (12 sideways "_bend", 12 up-down "_extend", each within +-15 degrees). Per frame the tail's joints
// minimise, by projected Gauss-Newton with Levenberg damping (analytic Jacobian: d x / d q_j = a_j x (x - o_j)
// for a hinge of world axis a_j through o_j and every point x beyond it),
//   E(q) = w_tube  sum_p max(0, r_p - R)^2            skin point p at most R from the tube's axis
//        + w_under sum_p max(0, c - z_p)^2            and not under the floor (clearance c)
//        + w_lie   sum_{k >= first_lying} (z_k - h_k - c)^2   vertebra k lying on the floor (h_k: its lying height)
//        + w_prev |q - q_prev|^2 + w_acc |q - 2 q_prev + q_prev2|^2 + w_wish |q - q_wish|^2
// with the joints clamped to their ranges. A tail with no room on the floor along a straight line so curls
// along the wall (the tube term turns the sideways joints) rather than standing up it (the lying term holds
// it down); it rises only when even its fully curled joints leave no room.
#pragma once
#include <Eigen/Geometry>
#include <vector>

#include "sim/rig.hpp"
#include "sim/skeleton.hpp"

namespace ratbody::sim {

struct TailChain {
  std::vector<int> bodies;      // vertebra_C1 .. C30, base to tip, each the child of the one before
  std::vector<int> joints;      // the caudal joints in forward-kinematics order
  std::vector<int> joint_link;  // index into `bodies` of each joint's body
  // A tail skin point as linear blend skinning moves it: x = sum_b w_b T_b p_b, over its bones; the bones of
  // the chain move in the solve, the others (the pelvis) do not.
  struct Part {
    int link;  // index into `bodies`, or -1 - body for a body outside the chain
    double w;
    Eigen::Vector3d local;  // the point in that body's frame (rest pose = bind pose)
  };
  struct Point {
    std::vector<Part> parts;
    int link = 0;  // the furthest link it moves with
  };
  std::vector<Point> points;       // tail skin points (every other vertex)
  std::vector<double> lie_height;  // per link: its origin's height above its lowest skin point, lying flat
  int first_lying = 0;             // links from here on lie on the floor (as at rest)
};

// `rig` in mm; `is_tail`: per skin vertex, whether the tail moves it. The tail lies from the first vertebra
// that touches the floor in the rest pose (the rat standing). Throws when the tail is not a chain.
TailChain make_tail_chain(const Rig& rig, const std::vector<char>& is_tail);

struct TailGoal {
  double tube_radius = 147;     // R, mm
  double floor_clearance = 1.5; // mm: the skin's lowest (fur, breathing and the first frames' settling move it)
  // Above the floor and inside the tube first (where both cannot be, the tail stays above the floor and the
  // rat is shifted in after), then lying;
  // a joint's change from the last frame weighs like 20 mm of error per radian.
  double w_tube = 400, w_under = 1600, w_lie = 20, w_prev = 400, w_acc = 200, w_wish = 20;
  const std::vector<double>* prev = nullptr;   // last frame's joints (all of the skeleton's); null: none
  const std::vector<double>* prev2 = nullptr;  // the frame before that; null: none
  const std::vector<double>* wish = nullptr;   // what the behaviour asks for; null: none
  int iterations = 8;
};

// Solves the tail joints of `pose` in place (the other joints and the root stay). Returns E at the end.
double solve_tail(const Skeleton& sk, const TailChain& tc, Pose& pose, const TailGoal& goal);

// World positions of the tail's points for `pose` (what the solve sees).
std::vector<Eigen::Vector3d> tail_points(const Skeleton& sk, const TailChain& tc, const Pose& pose);

}  // namespace ratbody::sim
