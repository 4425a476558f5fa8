// The positional features of f_b: shaders/positional_encoding.comp (vk) against kernels_ref/positional_encoding
// (ref) for a batch of frames of the demo model's 157 points (16 coordinates, 2 frequencies: 64 features into
// columns 3..66 of 67).
//   ratbody_bench --benchmark_filter=positional_encoding
#include <benchmark/benchmark.h>
#include <time.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {
void positional_encoding(benchmark::State& state, const char* backend) {
  const uint32_t frames = uint32_t(state.range(0)), T = 157;
  const PositionalEncodingOp op{T, 16, 2, T * frames, 67, 3};
  auto be = bench::backend(backend);
  Tensor coords = be->tensor(random_vector(size_t(T) * 16, 5, -1, 1)), dst = be->tensor(size_t(op.rows) * op.stride);
  be->positional_encoding(op, coords, dst);
  be->finish();
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) {
    be->positional_encoding(op, coords, dst);
    be->finish();
  }
  state.counters["frames/s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["frames/cpu-s"] = double(frames) * state.iterations() / (bench::process_cpu_seconds() - cpu0);
}
}  // namespace

BENCHMARK_CAPTURE(positional_encoding, vk, "vk")->Arg(1)->Arg(64)->Arg(1024)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(positional_encoding, ref, "ref")->Arg(1)->Arg(64)->Arg(1024)->UseRealTime()->Unit(benchmark::kMillisecond);
