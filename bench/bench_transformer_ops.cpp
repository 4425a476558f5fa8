// The Transformer pieces at the model's sizes, vk against ref: layer norm (64 frames x 300 tokens, d = 128),
// attention softmax (64 frames x 8 heads x 300 queries over 10 keys), one AdamW step over 1M parameters.
// Kernels: shaders/layernorm.comp, layernorm_bwd.comp, softmax.comp, softmax_bwd.comp, adamw.comp, point_l2.comp.
//   ratbody_bench --benchmark_filter='layernorm|softmax|adamw|point_l2'
// Rows are named after the kernel's shader (tests/test_kernel_names.cpp checks that every shader has one).
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {

void rate(benchmark::State& state, double elements) {
  state.counters["Gelem/s"] = benchmark::Counter(elements * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// The forward alone, and the backward alone (its forward run once before the loop): one row per kernel.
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

BENCHMARK_CAPTURE(layernorm, layernorm_vk, "vk", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(layernorm, layernorm_ref, "ref", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(layernorm, layernorm_bwd_vk, "vk", true)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(layernorm, layernorm_bwd_ref, "ref", true)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_vk, "vk", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_ref, "ref", false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_bwd_vk, "vk", true)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(softmax, softmax_bwd_ref, "ref", true)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(adamw, vk, "vk")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(adamw, ref, "ref")->UseRealTime()->Unit(benchmark::kMillisecond);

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
