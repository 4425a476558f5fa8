// ARAP on the welded 5376-vertex rat with the ten keypoints hard, 10 local/global iterations per frame, B frames
// at once: geom::ArapBatch on vk (the kernels arap_local, arap_rhs, arap_subst, gemm) and on ref (their
// kernels_ref twins), and geom::Arap (CHOLMOD, double, one thread), the reference the goal is against.
//   ratbody_bench --benchmark_filter=arap
// The kernels' rows (one call each, B = 64) say where an iteration's time goes.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <bit>
#include <cmath>
#include <ctime>
#include <random>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/arap_batch.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "kernels_ref/arap_subst.hpp"
#include "kernels_ref/arap_topology.hpp"
#include "sim/assets.hpp"
#include "sim/skin.hpp"

using namespace ratbody;
using namespace ratbody::geom;

namespace {

constexpr int kIterations = 10;

struct Rat {
  Mesh mesh;
  ArapConstraints cons;
  std::unique_ptr<Arap> arap;
  Rat() {
    const sim::WeldedSkin w = sim::weld(sim::read_skn(sim::rodent_skin(), "rodent_walker_skin.skn"));
    mesh.V.resize(static_cast<Eigen::Index>(w.vertices.size()), 3);
    mesh.F.resize(static_cast<Eigen::Index>(w.faces.size()), 3);
    for (size_t i = 0; i < w.vertices.size(); ++i) mesh.V.row(i) = 1000.0 * w.vertices[i].transpose();
    for (size_t f = 0; f < w.faces.size(); ++f) mesh.F.row(f) << w.faces[f][0], w.faces[f][1], w.faces[f][2];
    // Nose, eyes, ears, front paws, back paws, tail base (as tests/test_geom_rat.cpp).
    const std::vector<Eigen::Vector3d> anat = {{160, 0, 80},    {128, 12, 96},   {128, -12, 96},  {100, 18, 108},
                                               {100, -18, 108}, {88.8, 43, 1.4}, {88.8, -43, 1.4}, {-43, 41, 1},
                                               {-43, -41, 1},   {-62, 0, 72}};
    const ClosestPointTree tree(mesh);
    for (const auto& p : anat) cons.hard.push_back(tree.query(p).where);
    arap = std::make_unique<Arap>(mesh, cons);
  }
  // B rearing poses, 10–45° nose-up about the hip axis.
  std::vector<ArapFrame> frames(int B) const {
    std::vector<ArapFrame> out;
    const Eigen::Vector3d pivot(-40, 0, 70);
    for (int f = 0; f < B; ++f) {
      const double deg = 10.0 + 35.0 * (f % 97) / 96.0;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(-deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
      Eigen::MatrixXd T(10, 3);
      for (int k = 0; k < 10; ++k) {
        const Eigen::Vector3d p = surface_point_position(mesh.V, mesh.F, cons.hard[k]);
        T.row(k) = (k <= 6 ? Eigen::Vector3d(R * (p - pivot) + pivot) : p).transpose();
      }
      out.push_back({T, {}});
    }
    return out;
  }
};

const Rat& rat() {
  static const Rat r;
  return r;
}

// frames/s by wall time, and by the CPU seconds of all the process's threads (lavapipe's workers included):
// steadier than wall time when the shared machine is loaded.
void set_counters(benchmark::State& state, int B, double cpu_seconds) {
  state.counters["frames/s"] = benchmark::Counter(B, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["frames/cpu-s"] = double(B) * state.iterations() / cpu_seconds;
  state.counters["B"] = B;
}

void arap_batch(benchmark::State& state, const char* backend) {
  const int B = state.range(0);
  const auto frames = rat().frames(B);
  auto be = bench::backend(backend);
  ArapBatch batch(*be, *rat().arap);
  batch.solve(rat().frames(1), 1);  // pipelines built outside the timing
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) benchmark::DoNotOptimize(batch.solve(frames, kIterations));
  set_counters(state, B, bench::process_cpu_seconds() - cpu0);
}

void arap_cholmod(benchmark::State& state) {
  const int B = state.range(0);
  const auto frames = rat().frames(B);
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) benchmark::DoNotOptimize(rat().arap->solve(frames, kIterations));
  set_counters(state, B, bench::process_cpu_seconds() - cpu0);
}

// One kernel call at B = 64 frames (k = 192 right-hand sides), to see where an iteration goes.
void arap_kernel(benchmark::State& state, const char* backend, int which) {
  const int B = 64;
  const Mesh& m = rat().mesh;
  const uint32_t n = m.num_vertices(), nf = m.num_faces();
  auto be = bench::backend(backend);
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = m.V;
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = m.F;
  const auto ring = ref::arap_ring<float>(n, nf, Vr.data(), Fr.data());
  const ArapRingTensors mt{be->tensor_u32(ring.offset), be->tensor(ring.local), be->tensor(ring.rhs)};
  std::vector<float> U(size_t(n) * B * 3), R(size_t(n) * B * 6);
  for (uint32_t k = 0; k < n; ++k)
    for (int b = 0; b < B; ++b)
      for (int d = 0; d < 3; ++d) U[(size_t(k) * B + b) * 3 + d] = float(Vr(k, d) * (1 + 0.01 * b));
  for (size_t i = 0; i < R.size(); ++i) R[i] = i % 6 == 0 || i % 6 == 4 ? 1.0f : 0.0f;  // identities' rows 0, 1
  Tensor tU = be->tensor(U), tR = be->tensor(R), rhs = be->tensor(U.size());
  const ArapOp op{n, uint32_t(B)};
  for (auto _ : state) {
    if (which == 0) be->arap_local(op, mt, tU, tR);
    if (which == 1) be->arap_rhs(op, mt, tR, rhs);
    be->finish();
  }
  state.counters["vertex-frames/s"] = benchmark::Counter(double(n) * B, benchmark::Counter::kIsIterationInvariantRate);
}

// One substitution walk shaped like the rat factor's (5376 rows, ~10 entries per row: ArapBatch's factor has
// 54.5k entries) with k = 192 right-hand sides (B = 64 frames), random entries.
void arap_subst(benchmark::State& state, const char* backend) {
  const uint32_t rows = 5376, k = 192;
  std::mt19937_64 rng(3);
  std::vector<uint32_t> rw, ew;
  for (uint32_t r = 0; r < rows; ++r) {
    const uint32_t count = r == 0 ? 0 : uint32_t(rng() % std::min<uint32_t>(r + 1, 21));
    for (uint32_t e = 0; e < count; ++e) {
      ew.push_back(std::bit_cast<uint32_t>(0.4f / float(count)));
      ew.push_back(uint32_t(rng() % r));
    }
    rw.insert(rw.end(), {uint32_t(ew.size() / 2), r, r, std::bit_cast<uint32_t>(1.0f)});
  }
  auto be = bench::backend(backend);
  const ref::ArapSubstBlocks bl = ref::arap_subst_blocks(rows, rw.data(), ew.data(), rows);
  Tensor trows = be->tensor_u32(bl.block_words), tent = be->tensor_u32(bl.entry_words);
  Tensor b = be->tensor(random_vector(size_t(rows) * k, 1)), x = be->tensor(size_t(rows) * k);
  for (auto _ : state) {
    be->arap_subst({bl.blocks, k, rows, rows}, trows, tent, b, x);
    be->finish();
  }
  state.counters["entries"] = double(ew.size() / 2);
  state.counters["Gentry-rhs/s"] = benchmark::Counter(double(ew.size() / 2) * k * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// The alternative global step not taken: a dense precomputed solve operator (A⁻¹, n × n floats, 115.6 MB
// for the rat) applied to the 3B right-hand sides by the project's gemm — one gemm per iteration
// (2 n² · 3B flops: 11.1 GFLOP at B = 64) against the two arap_subst walks of the sparse factor.
void arap_dense_alternative(benchmark::State& state) {
  const uint32_t n = 5376, k = 192;
  auto be = bench::backend("vk");
  Tensor Ainv = be->tensor(random_vector(size_t(n) * n, 7)), b = be->tensor(random_vector(size_t(n) * k, 8));
  Tensor x = be->tensor(size_t(n) * k);
  for (auto _ : state) {
    be->gemm({.M = n, .N = k, .K = n}, Ainv, b, x);
    be->finish();
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * n * k * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void sizes(benchmark::internal::Benchmark* b) { b->Arg(1)->Arg(64)->UseRealTime()->Unit(benchmark::kMillisecond); }
// B = 1024: one run (tens of seconds on ref and CHOLMOD).
void large(benchmark::internal::Benchmark* b) { b->Arg(1024)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond); }

}  // namespace

BENCHMARK_CAPTURE(arap_batch, vk, "vk")->Apply(sizes);
BENCHMARK_CAPTURE(arap_batch, ref, "ref")->Apply(sizes);
BENCHMARK(arap_cholmod)->Apply(sizes);
BENCHMARK_CAPTURE(arap_batch, vk, "vk")->Apply(large);
BENCHMARK_CAPTURE(arap_batch, ref, "ref")->Apply(large);
BENCHMARK(arap_cholmod)->Apply(large);
BENCHMARK_CAPTURE(arap_kernel, arap_local_vk, "vk", 0)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(arap_kernel, arap_local_ref, "ref", 0)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(arap_kernel, arap_rhs_vk, "vk", 1)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(arap_kernel, arap_rhs_ref, "ref", 1)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(arap_subst, vk, "vk")->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(arap_subst, ref, "ref")->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(arap_dense_alternative)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
