// Reduction throughput: shaders/reduce_rows.comp and reduce_cols.comp (vk) against kernels_ref/reduce.cpp.
//   ratbody_bench --benchmark_filter=reduce
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {
void reduce_backend(benchmark::State& state, const char* backend, ReduceAxis axis) {
  const uint32_t rows = state.range(0), cols = state.range(1);
  auto be = bench::backend(backend);
  Tensor x = be->tensor(random_vector(size_t(rows) * cols, 1));
  Tensor y = be->tensor(axis == ReduceAxis::rows ? cols : rows);
  be->reduce_sum(axis, rows, cols, x, y);
  be->finish();
  for (auto _ : state) {
    be->reduce_sum(axis, rows, cols, x, y);
    be->finish();
  }
  state.counters["Gelem/s"] = benchmark::Counter(double(rows) * cols * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
// (rows, cols): a bias gradient over 64 frames x 300 points at d = 128, and per-row sums of the same.
void shapes(benchmark::internal::Benchmark* b) { b->Args({19200, 128})->UseRealTime()->Unit(benchmark::kMillisecond); }
}  // namespace

BENCHMARK_CAPTURE(reduce_backend, reduce_rows_vk, "vk", ReduceAxis::rows)->Apply(shapes);
BENCHMARK_CAPTURE(reduce_backend, reduce_rows_ref, "ref", ReduceAxis::rows)->Apply(shapes);
BENCHMARK_CAPTURE(reduce_backend, reduce_cols_vk, "vk", ReduceAxis::cols)->Apply(shapes);
BENCHMARK_CAPTURE(reduce_backend, reduce_cols_ref, "ref", ReduceAxis::cols)->Apply(shapes);
