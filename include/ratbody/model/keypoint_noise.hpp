// Gaussian keypoint noise, as a detector's jitter: a training augmentation (ratbody train --augment-noise), the
// test-time noise of `ratbody eval --keypoint-noise`, and eval's test-time augmentation (--tta).
#pragma once
#include <random>

#include "ratbody/model/frames.hpp"

namespace ratbody::model {

// Adds noise(rng) to each coordinate (x, y, z) of every observed keypoint of `f`, in keypoint order. The
// distribution is taken by reference and kept by the caller across frames: libstdc++'s normal_distribution makes
// its draws in pairs and keeps the second for the next call, so a distribution made afresh per frame would give
// other numbers (and other bytes downstream) than one used for the whole set.
void add_keypoint_noise(Frame& f, std::normal_distribution<double>& noise, std::mt19937_64& rng);

}  // namespace ratbody::model
