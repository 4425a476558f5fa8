// Element-wise throughput: shaders/elementwise.comp (vk) against kernels_ref/elementwise.cpp (ref).
//   ratbody_bench --benchmark_filter=elementwise
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {
void elementwise(benchmark::State& state, const char* backend, EwOp op) {
  const size_t n = state.range(0);
  auto be = bench::backend(backend);
  Tensor a = be->tensor(random_vector(n, 1)), b = be->tensor(random_vector(n, 2)), y = be->tensor(n);
  be->elementwise(op, a, &b, y);
  be->finish();
  for (auto _ : state) {
    be->elementwise(op, a, &b, y);
    be->finish();
  }
  state.counters["Gelem/s"] = benchmark::Counter(n * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
}  // namespace

BENCHMARK_CAPTURE(elementwise, add_vk, "vk", EwOp::add)->Arg(1 << 20)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(elementwise, add_ref, "ref", EwOp::add)->Arg(1 << 20)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(elementwise, gelu_bwd_vk, "vk", EwOp::gelu_bwd)->Arg(1 << 20)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(elementwise, gelu_bwd_ref, "ref", EwOp::gelu_bwd)->Arg(1 << 20)->UseRealTime()->Unit(benchmark::kMillisecond);
