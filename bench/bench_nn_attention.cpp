// nn::MultiHeadAttention forward + backward at the decoder's cross-attention size: 64 frames, 300 surface
// queries over 10 keypoint keys, d = 128, 8 heads; vk against ref.
//   ratbody_bench --benchmark_filter=attention
#include <benchmark/benchmark.h>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"
#include "ratbody/nn/attention.hpp"

using namespace ratbody;

namespace {
void attention_fwd_bwd(benchmark::State& state, const char* backend) {
  const nn::AttentionShape s{uint32_t(state.range(0)), 300, 10};
  const uint32_t d = 128;
  auto be = bench::backend(backend);
  auto a = nn::MultiHeadAttention::create(*be, d, 8, 1);
  const size_t nq = size_t(s.batch) * s.lq * d, nk = size_t(s.batch) * s.lk * d;
  Tensor xq = be->tensor(random_vector(nq, 2)), xkv = be->tensor(random_vector(nk, 3)), y = be->tensor(nq);
  Tensor dy = be->tensor(random_vector(nq, 4)), dxq = be->tensor(nq), dxkv = be->tensor(nk);
  nn::MultiHeadAttention::Cache cache;
  for (auto _ : state) {
    a.forward(*be, s, xq, xkv, nullptr, y, cache);
    a.backward(*be, s, xq, xkv, nullptr, cache, dy, dxq, dxkv);
    be->finish();
  }
  state.counters["frames/s"] = benchmark::Counter(s.batch, benchmark::Counter::kIsIterationInvariantRate);
}
}  // namespace

BENCHMARK_CAPTURE(attention_fwd_bwd, vk, "vk")->Arg(64)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(attention_fwd_bwd, ref, "ref")->Arg(64)->UseRealTime()->Unit(benchmark::kMillisecond);
