// Test support: the simulator's small preset (240 frames per session, 60 labelled), made once per test process,
// with its D1-a split's labelled frames, for the model's tests.
#pragma once
#include <string>
#include <vector>

#include "ratbody/data/dataset.hpp"
#include "ratbody/model/frames.hpp"
#include "ratbody/sim/simulate.hpp"
#include "support/files.hpp"

namespace ratbody::test {

struct SmallDataset {
  std::string dir;
  data::Dataset d;
  std::vector<model::Frame> all, train, val, test;  // every frame; D1-a's labelled training, validation, test frames
};

inline const SmallDataset& small_dataset() {
  static const SmallDataset out = [] {
    SmallDataset x;
    x.dir = temp_path("model_small");
    sim::SimulateOptions o;
    o.out = x.dir;
    sim::simulate(o);
    x.d = data::read_dataset(x.dir);
    x.all = model::dataset_frames(x.d);
    const auto& s = x.d.splits.at("D1-a");
    x.train = model::frames_in(x.all, s.train, true);
    x.val = model::frames_in(x.all, s.val, true);
    x.test = model::frames_in(x.all, s.test, true);
    return x;
  }();
  return out;
}

}  // namespace ratbody::test
