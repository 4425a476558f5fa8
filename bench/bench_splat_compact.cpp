// GaussianRat's densification compaction (splat_compact, issue 18): one round on 100k bound Gaussians, vk against
// ref — the scan of 2n survivor/child flags (splat_scan) and the compaction of every field a round rebuilds, as
// SplatTrainer's densify does: bary 3, offset 1, log_scale 3, rotation 4, opacity 1, colour 3 (value with the
// children's move on bary, and the two Adam moments with zero children) and the face ids. Flags seeded: 95 % kept, 5 %
// of the kept with a child. Tensors stay on the backend (densify uploads and reads them around this).
//   ratbody_bench --benchmark_filter=splat_compact
#include <benchmark/benchmark.h>

#include <random>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {

void splat_compact(benchmark::State& state, const char* name) {
  const uint32_t n = uint32_t(state.range(0));
  auto be = bench::backend(name);
  std::mt19937_64 rng(n);
  std::bernoulli_distribution keep(0.95), child(0.05);
  std::vector<uint32_t> flags(2 * size_t(n), 0);
  uint32_t rows = 0;
  for (uint32_t i = 0; i < n; ++i) {
    flags[i] = keep(rng);
    flags[n + i] = flags[i] && child(rng);
    rows += flags[i] + flags[n + i];
  }
  const Tensor flag_words = be->tensor_u32(flags);
  Tensor offsets = be->tensor(2 * size_t(n) + 1);
  const uint32_t widths[] = {3, 1, 3, 4, 1, 3};
  struct Field {
    uint32_t cols;
    Tensor value, m, v, out_value, out_m, out_v;
  };
  std::vector<Field> fields;
  uint64_t seed = 10;
  for (uint32_t c : widths)
    fields.push_back({c, be->tensor(random_vector(size_t(n) * c, seed++)), be->tensor(random_vector(size_t(n) * c, seed++)),
                      be->tensor(random_vector(size_t(n) * c, seed++)), be->tensor(size_t(rows) * c),
                      be->tensor(size_t(rows) * c), be->tensor(size_t(rows) * c)});
  const Tensor delta = be->tensor(random_vector(3 * size_t(n), 3)), face = be->tensor(random_vector(n, 4));
  Tensor face_out = be->tensor(rows);
  auto once = [&] {
    be->splat_scan(SplatScanOp{2 * n}, flag_words, nullptr, offsets);
    for (size_t k = 0; k < fields.size(); ++k) {
      Field& f = fields[k];
      SplatCompactOp op{n, f.cols, rows, false};
      be->splat_compact(op, f.value, flag_words, offsets, k == 0 ? &delta : nullptr, f.out_value);
      op.zero_children = true;
      be->splat_compact(op, f.m, flag_words, offsets, nullptr, f.out_m);
      be->splat_compact(op, f.v, flag_words, offsets, nullptr, f.out_v);
    }
    be->splat_compact(SplatCompactOp{n, 1, rows, false}, face, flag_words, offsets, nullptr, face_out);
    be->read(face_out.slice(0, 1));
  };
  once();
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) once();
  state.counters["cpu_s_per_round"] = (bench::process_cpu_seconds() - cpu0) / double(state.iterations());
  state.counters["rows_out"] = rows;
}

}  // namespace

BENCHMARK_CAPTURE(splat_compact, vk, "vk")->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_compact, ref, "ref")->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
