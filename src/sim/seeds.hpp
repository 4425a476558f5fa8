// The simulator's random streams: one std::mt19937_64 per rat and purpose, seeded from --seed and a key, so a
// new stream (a new purpose) leaves every other stream, and so every other byte, as it was.
#pragma once
#include <cstdint>

namespace ratbody::sim {

// Keys, plus the rat's age in weeks.
inline constexpr std::uint64_t kSeedIndividual = 10;   // make_individual: size, girth, shape, beads
inline constexpr std::uint64_t kSeedBehaviour = 100;   // make_sequence
inline constexpr std::uint64_t kSeedObserve = 1000;    // observe: triangulation and keypoint noise, unlabelled order
inline constexpr std::uint64_t kSeedTruth = 5000;      // truth_markers.csv: the virtual points' triangulation error

inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t k) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + k * 0xBF58476D1CE4E5B9ull + 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace ratbody::sim
