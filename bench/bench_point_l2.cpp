// L_3D (masked point distances and their gradient), vk against ref: shaders/point_l2.comp.
//   ratbody_bench --benchmark_filter=point_l2
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;
using ratbody::bench::rate;

namespace {

// L_3D at a training batch: 64 frames x 157 surface points (the union of the paper's three rats).
void point_l2(benchmark::State& state, const char* backend) {
  const uint32_t n = 64 * 157;
  auto be = bench::backend(backend);
  Tensor p = be->tensor(random_vector(3 * n, 1, -100, 100)), t = be->tensor(random_vector(3 * n, 2, -100, 100));
  Tensor m = be->tensor(random_vector(n, 3, 0, 1)), d = be->tensor(n), g = be->tensor(3 * n);
  for (auto _ : state) {
    be->point_l2({n, 1.0f / n}, p, t, m, d, g);
    be->finish();
  }
  rate(state, double(n));
}

}  // namespace

BENCHMARK_CAPTURE(point_l2, vk, "vk")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(point_l2, ref, "ref")->UseRealTime()->Unit(benchmark::kMillisecond);
