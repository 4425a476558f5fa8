// Smooth 60 Hz behaviour: a seeded schedule of walking/turning, rearing on the hind feet (the reference pose),
// curling and grooming, stretching, and sniffing with head sweeps, cross-faded into joint angles (clamped to the
// joints' ranges) and a root motion on the floor (walking, along the tube's wall). Each frame is then settled:
// the body shifted off the wall; the tail solved to lie on the floor and curl along the wall (tail_solve.hpp),
// so every skin point stays in the tube; the lowest body point on the floor (z = 0); and the feet put on the
// floor in every behaviour by a small inverse kinematics of each leg (foot_contact.hpp: stance paws pinned).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/individual.hpp"

namespace ratbody::sim {

enum class Behaviour { Walk, Rear, Groom, Stretch, Sniff };
const char* behaviour_name(Behaviour b);

struct SequenceOptions {
  int frames = 600;
  double fps = 60.0;
  double tube_radius_mm = 150.0;  // the 300 mm acrylic tube, centred on the dome axis
  std::uint64_t seed = 1;
};

struct SequenceFrame {
  Pose pose;
  Behaviour behaviour;  // the dominant one
  double t = 0;         // seconds
  // Stance, in every behaviour: the paw (front left, front right, back left, back right, as the keypoints) is
  // held where it stands on the floor (within 1.5 mm of where it was put down, its lowest point within 1.5 mm
  // of the floor) until it lifts off.
  std::array<bool, 4> planted{};
};

struct Sequence {
  std::vector<SequenceFrame> frames;
  int reference_frame = -1;  // the frame of the first full rear
};

Sequence make_sequence(const Individual& ind, const SequenceOptions& opt);

}  // namespace ratbody::sim
