// L_p and its gradient: shaders/position_consistency.comp + position_consistency_gather.comp (vk) against
// kernels_ref/position_consistency.hpp (ref), for a batch of frames of the demo model's 157 points.
//   ratbody_bench --benchmark_filter=position_consistency
#include <benchmark/benchmark.h>

#include <array>

#include "bench/bench_context.hpp"
#include "kernels_ref/position_consistency.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {
void position_consistency(benchmark::State& state, const char* backend) {
  const uint32_t n = 157, frames = uint32_t(state.range(0));
  std::vector<std::array<int, 3>> nb(n);
  for (uint32_t j = 0; j < n; ++j) nb[j] = {int((j + 1) % n), int((j + 3) % n), int((j + 7) % n)};
  const std::vector<float> r = random_vector(4 * n, 3, -0.5f, 1.5f);
  std::vector<double> w(3 * n), eta(n);
  for (uint32_t j = 0; j < n; ++j) {
    for (int q = 0; q < 3; ++q) w[3 * j + q] = r[4 * j + q];
    eta[j] = 0.3 * r[4 * j + 3];
  }
  const auto t = ref::position_consistency_tables(n, nb, w, eta);
  auto be = bench::backend(backend);
  const PositionConsistencyTensors tt{be->tensor_u32(t.neighbours), be->tensor(t.coef), be->tensor_u32(t.user_offset),
                                      be->tensor_u32(t.users)};
  Tensor x = be->tensor(random_vector(size_t(3) * n * frames, 4)), dist = be->tensor(size_t(n) * frames),
         grad = be->tensor(size_t(3) * n * frames);
  be->position_consistency({frames, n, 1.0f / n}, tt, x, dist, grad);
  be->finish();
  for (auto _ : state) {
    be->position_consistency({frames, n, 1.0f / n}, tt, x, dist, grad);
    be->finish();
  }
  state.counters["frames/s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
}
}  // namespace

BENCHMARK_CAPTURE(position_consistency, vk, "vk")->Arg(64)->Arg(1024)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(position_consistency, ref, "ref")->Arg(64)->Arg(1024)->UseRealTime()->Unit(benchmark::kMillisecond);
