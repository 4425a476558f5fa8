// One AdamW step over 1M parameters, vk against ref: shaders/adamw.comp.
//   ratbody_bench --benchmark_filter=adamw
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;
using ratbody::bench::rate;

namespace {

void adamw(benchmark::State& state, const char* backend) {
  const size_t n = 1 << 20;
  auto be = bench::backend(backend);
  Tensor p = be->tensor(random_vector(n, 1)), g = be->tensor(random_vector(n, 2)), m = be->tensor(n), v = be->tensor(n);
  be->fill(m, 0.0f);
  be->fill(v, 0.0f);
  uint32_t step = 0;
  for (auto _ : state) {
    be->adamw({.step = ++step}, p, g, m, v);
    be->finish();
  }
  rate(state, double(n));
}

}  // namespace

BENCHMARK_CAPTURE(adamw, vk, "vk")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(adamw, ref, "ref")->UseRealTime()->Unit(benchmark::kMillisecond);
