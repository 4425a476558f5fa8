// Attention softmax at the model's sizes (64 frames x 8 heads x 300 queries over 10 keys), vk against ref:
// shaders/softmax.comp and softmax_bwd.comp, one row each (the backward's forward run once before the loop).
//   ratbody_bench --benchmark_filter=softmax
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;
using ratbody::bench::rate;

namespace {

void softmax(benchmark::State& state, const char* backend, bool backward) {
  const uint32_t rows = 64 * 8 * 300, cols = 10;
  const size_t n = size_t(rows) * cols;
  auto be = bench::backend(backend);
  Tensor x = be->tensor(random_vector(n, 1)), dy = be->tensor(random_vector(n, 2)), y = be->tensor(n), dx = be->tensor(n);
  be->softmax({rows, cols, 0.25f}, x, nullptr, y);
  be->finish();
  for (auto _ : state) {
    if (backward)
      be->softmax_backward({rows, cols, 0.25f}, y, dy, dx);
    else
      be->softmax({rows, cols, 0.25f}, x, nullptr, y);
    be->finish();
  }
  rate(state, double(n));
}

}  // namespace

BENCHMARK_CAPTURE(softmax, softmax_vk, "vk", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_ref, "ref", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_bwd_vk, "vk", true)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_bwd_ref, "ref", true)->UseRealTime()->Unit(benchmark::kMillisecond);
