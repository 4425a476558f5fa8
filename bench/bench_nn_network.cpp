// The RatBodyFormer core (nn::Network, docs/model.md) at the paper's size — d = 128, 8 heads, FFN 512,
// 3 encoder and 3 decoder layers, K = 10 keypoints, N = 157 surface points — on vk and ref:
//   training step: forward, L_3D (point_l2), backward, AdamW, for a batch of 64 frames, after one untimed
//   step (bench/peer_torch.py likewise times its third step);
//   inference: frames per second for batches of 1, 64 and 1024 (run 64 frames at a time: the decoder's
//   attention probabilities for 1024 frames would not fit one 128 MiB storage buffer), after one untimed
//   single-frame pass (as the peer).
// The CPU column is process CPU time (every thread: ref's pool, lavapipe's workers), steadier than wall time
// on a shared machine. The same network in PyTorch: bench/peer_torch.py.
//   ratbody_bench --benchmark_filter=network
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>

#include "bench/bench_context.hpp"
#include "kernels_ref/parallel.hpp"
#include "ratbody/check.hpp"
#include "ratbody/nn/adamw.hpp"
#include "ratbody/nn/network.hpp"

using namespace ratbody;

namespace {

constexpr uint32_t kK = 10, kN = 157, kChunk = 64;

nn::NetworkConfig paper_config() {
  nn::NetworkConfig c;
  c.token_features = 3 + 64;
  return c;
}

void network_train_step(benchmark::State& state, const char* backend) {
  const uint32_t batch = state.range(0);
  auto be = bench::backend(backend);
  nn::Network net(*be, paper_config());
  nn::AdamW opt(*be, net.parameters(), {});
  const uint32_t F = paper_config().token_features, n = batch * kN;
  Tensor fp = be->tensor(random_vector(size_t(batch) * kK * F, 1)), fb = be->tensor(random_vector(size_t(n) * F, 2));
  Tensor target = be->tensor(random_vector(3 * n, 3)), mask = be->tensor(std::vector<float>(n, 1.0f));
  Tensor delta = be->tensor(3 * n), dist = be->tensor(n), grad = be->tensor(3 * n);
  auto step = [&] {
    nn::Network::Cache c;
    net.forward(*be, {batch, kK, kN}, fp, fb, nullptr, delta, c);
    be->point_l2({n, 1.0f / n}, delta, target, mask, dist, grad);
    net.backward(*be, {batch, kK, kN}, fp, fb, nullptr, c, grad);
    opt.step(*be, 1e-4f);
    be->finish();
  };
  step();  // warm-up, untimed
  for (auto _ : state) step();
  state.counters["frames/s"] = benchmark::Counter(batch, benchmark::Counter::kIsIterationInvariantRate);
  if (std::string(backend) == "ref") state.SetLabel(std::to_string(ref::threads()) + " threads");
}

void network_inference(benchmark::State& state, const char* backend) {
  const uint32_t batch = state.range(0), chunk = std::min(batch, kChunk);
  auto be = bench::backend(backend);
  nn::Network net(*be, paper_config());
  const uint32_t F = paper_config().token_features;
  Tensor fp = be->tensor(random_vector(size_t(chunk) * kK * F, 1));
  Tensor fb = be->tensor(random_vector(size_t(chunk) * kN * F, 2)), delta = be->tensor(size_t(chunk) * kN * 3);
  {  // warm-up, untimed: one frame
    nn::Network::Cache c;
    net.forward(*be, {1, kK, kN}, fp, fb, nullptr, delta, c);
    be->finish();
  }
  for (auto _ : state) {
    for (uint32_t done = 0; done < batch; done += chunk) {
      nn::Network::Cache c;
      net.forward(*be, {chunk, kK, kN}, fp, fb, nullptr, delta, c);
    }
    be->finish();
  }
  state.counters["frames/s"] = benchmark::Counter(batch, benchmark::Counter::kIsIterationInvariantRate);
  if (std::string(backend) == "ref") state.SetLabel(std::to_string(ref::threads()) + " threads");
}

}  // namespace

BENCHMARK_CAPTURE(network_train_step, vk, "vk")->Arg(64)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(network_train_step, ref, "ref")->Arg(64)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(network_inference, vk, "vk")->Arg(1)->Arg(64)->Arg(1024)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(network_inference, ref, "ref")->Arg(1)->Arg(64)->Arg(1024)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond)->Iterations(1);
