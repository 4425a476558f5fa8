// GEMM throughput: shaders/gemm.comp (vk), kernels_ref/gemm.cpp (ref) and OpenBLAS cblas_sgemm (peer),
// in one run, at the shapes of the model's layers and one square. Counter GFLOP/s.
//   ratbody_bench --benchmark_filter=gemm [--benchmark_format=json]
#include <benchmark/benchmark.h>
#include <cblas.h>

#include <memory>

#include "bench/bench_context.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/check.hpp"
#include "ratbody/gpu/context.hpp"

using namespace ratbody;

namespace {

void set_rate(benchmark::State& state, double flops) {
  state.counters["GFLOP/s"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void gemm_backend(benchmark::State& state, const char* backend) {
  const uint32_t M = state.range(0), K = state.range(1), N = state.range(2);
  auto be = bench::backend(backend);
  Tensor a = be->tensor(random_vector(size_t(M) * K, 1)), b = be->tensor(random_vector(size_t(K) * N, 2));
  Tensor c = be->tensor(size_t(M) * N);
  GemmOp op{.M = M, .N = N, .K = K};
  be->gemm(op, a, b, c);  // warm-up: pipeline creation is not measured
  be->finish();
  for (auto _ : state) {
    be->gemm(op, a, b, c);
    be->finish();
  }
  set_rate(state, op.flops());
  if (std::string(backend) == "vk") state.SetLabel(bench::context()->device().name);
}

void BM_gemm_vk(benchmark::State& s) { gemm_backend(s, "vk"); }
void BM_gemm_ref(benchmark::State& s) { gemm_backend(s, "ref"); }

void BM_gemm_openblas(benchmark::State& state) {
  const int M = state.range(0), K = state.range(1), N = state.range(2);
  auto a = random_vector(size_t(M) * K, 1), b = random_vector(size_t(K) * N, 2);
  std::vector<float> c(size_t(M) * N);
  for (auto _ : state) {
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, M, N, K, 1.0f, a.data(), K, b.data(), N, 0.0f, c.data(), N);
    benchmark::DoNotOptimize(c.data());
  }
  set_rate(state, 2.0 * M * N * K);
  state.SetLabel("OpenBLAS " + std::to_string(openblas_get_num_threads()) + " threads");
}

// (M, K, N)
void shapes_cpu(benchmark::internal::Benchmark* b) {
  b->ArgNames({"M", "K", "N"});
  b->Args({4096, 128, 128})->Args({4096, 128, 512})->Args({4096, 512, 128})->Args({1024, 1024, 1024});
  b->Unit(benchmark::kMillisecond);
}
void shapes(benchmark::internal::Benchmark* b) {
  shapes_cpu(b);
  b->UseRealTime();
}

}  // namespace

BENCHMARK(BM_gemm_vk)->Apply(shapes);
// The same, rated by the CPU time of all the process's threads (lavapipe's workers included): steadier
// than wall time on a shared machine, and the figure to compare tiles by.
BENCHMARK(BM_gemm_vk)->Name("BM_gemm_vk_cputime")->Apply(shapes_cpu)->MeasureProcessCPUTime();
BENCHMARK(BM_gemm_ref)->Apply(shapes)->Iterations(1);
BENCHMARK(BM_gemm_openblas)->Apply(shapes);
BENCHMARK(BM_gemm_openblas)->Name("BM_gemm_openblas_cputime")->Apply(shapes_cpu)->MeasureProcessCPUTime();
