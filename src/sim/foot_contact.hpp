// Feet on the floor, in every behaviour. Each paw is, frame by frame, in one of three states:
//   stance  the paw keypoint is held at one place on the floor (the height where the paw's lowest skin point
//           touches it), the paw's pitch as the behaviour has it;
//   swing   it moves from where it was to its next place on the floor (smoothstep in time, lifted on the way);
//   free    it moves as the behaviour has it (a front paw while the rat is up on its hind feet).
// Which paws bear weight: walking, the gait decides (a paw is down where its own lift is in the lowest 30 % of
// the stride around it); otherwise the hind paws always and the front paws unless the rat is up (rearing,
// grooming). A paw in stance that its leg can no longer hold where it is (a joint at its range), or that the
// body has carried far from where the behaviour's leg would put it, takes a step; a hind paw left alone while
// its partner steps slides instead (at most 0.04 body lengths a frame, not planted), or the rat comes down
// onto it, so that the rat never rests on its tail alone. The legs follow by damped
// least squares on their joints (clamped to their ranges), started from the last frame's solve.
#pragma once
#include <array>
#include <vector>

#include "sim/behaviour.hpp"
#include "sim/individual.hpp"

namespace ratbody::sim {

struct ContactInputs {
  std::vector<double> gait;    // per frame: weight of walking in the mix (0..1)
  std::vector<double> ground;  // per frame: 1 on all fours, 0 up on the hind feet
  double tube_radius = 147;    // mm: no paw is put down or carried beyond it
};

// Turns the leg joints of every frame's pose and sets each frame's `planted` (the paws in stance).
void put_feet_on_the_floor(const Individual& ind, std::vector<SequenceFrame>& frames, const ContactInputs& in);

}  // namespace ratbody::sim
