// Layer norm at the model's sizes (64 frames x 300 tokens, d = 128), vk against ref: shaders/layernorm.comp and
// layernorm_bwd.comp, one row each.
//   ratbody_bench --benchmark_filter=layernorm
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;
using ratbody::bench::rate;

namespace {

// The forward alone, and the backward alone (its forward run once before the loop).
void layernorm(benchmark::State& state, const char* backend, bool backward) {
  const uint32_t rows = 64 * 300, cols = 128;
  const size_t n = size_t(rows) * cols;
  auto be = bench::backend(backend);
  Tensor x = be->tensor(random_vector(n, 1)), g = be->tensor(random_vector(cols, 2)), b = be->tensor(random_vector(cols, 3));
  Tensor dy = be->tensor(random_vector(n, 4)), y = be->tensor(n), dx = be->tensor(n), mean = be->tensor(rows),
         rstd = be->tensor(rows), dg = be->tensor(cols), db = be->tensor(cols);
  be->layernorm({rows, cols}, x, g, b, y, mean, rstd);
  be->finish();
  for (auto _ : state) {
    if (backward)
      be->layernorm_backward({rows, cols}, x, g, mean, rstd, dy, dx, dg, db);
    else
      be->layernorm({rows, cols}, x, g, b, y, mean, rstd);
    be->finish();
  }
  rate(state, double(n));
}

}  // namespace

BENCHMARK_CAPTURE(layernorm, layernorm_vk, "vk", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(layernorm, layernorm_ref, "ref", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(layernorm, layernorm_bwd_vk, "vk", true)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(layernorm, layernorm_bwd_ref, "ref", true)->UseRealTime()->Unit(benchmark::kMillisecond);
