// Checking kernels: run one operation on two backends with the same seeded random inputs, the output
// poisoned with NaN first, and compare by normalised error sum (a-b)^2 / sum b^2. Used by the tests and
// by `ratbody selfcheck`.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "ratbody/backend.hpp"

namespace ratbody {

namespace gpu {
class Context;
}

// sum (a-b)^2 / sum b^2 in double; infinity when sizes differ or a value is NaN; 0 when both are all 0.
double normalised_error(std::span<const float> a, std::span<const float> b);

// n uniform values in [lo, hi) from a seeded generator (never zeros).
std::vector<float> random_vector(size_t n, uint64_t seed, float lo = -1.0f, float hi = 1.0f);

struct KernelCase {
  std::vector<std::vector<float>> inputs;  // uploaded to the backend in order
  size_t output_size = 0;
  std::vector<float> output_init;          // initial output (e.g. C when beta != 0); NaN-poisoned when empty
  std::function<void(Backend&, std::vector<Tensor>& inputs, Tensor& output)> run;
};

// Uploads the inputs, poisons (or initialises) the output, runs the case and reads the output back.
std::vector<float> run_case(Backend& backend, const KernelCase& kc);

struct SelfCheckRow {
  std::string kernel, shape;
  double error = 0, tolerance = 0;
  bool pass = false;
};

// Every kernel on vk against ref at a few shapes (edge tiles included), seeded random inputs.
std::vector<SelfCheckRow> selfcheck(std::shared_ptr<gpu::Context> context, uint64_t seed);

// The cases selfcheck runs, by kernel name: used by tests too, so both exercise the same shapes.
struct NamedCase {
  std::string kernel, shape;
  double tolerance;
  KernelCase kc;
};
std::vector<NamedCase> standard_cases(uint64_t seed);

}  // namespace ratbody
