// L_s and its gradient: shaders/silhouette_loss.comp + silhouette_loss_reduce.comp (vk) against
// kernels_ref/silhouette_loss.hpp (ref), for a batch of frames of the demo model's 157 points seen by 15 cameras
// of 1440 × 1080 pixels. Every frame's 15 records point at the same 15 distance transforms (23.3 Mi floats, one
// tensor): 1024 frames of their own would be 93 GiB. The points differ per frame.
//   ratbody_bench --benchmark_filter=silhouette_loss
#include <benchmark/benchmark.h>
#include <time.h>

#include <cmath>
#include <random>

#include "bench/bench_context.hpp"
#include "kernels_ref/silhouette_loss.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {
constexpr uint32_t kViews = 15, kW = 1440, kH = 1080, kPoints = 157;

struct Scene {
  std::vector<float> cameras1, dt;  // the 15 records of one frame, the 15 transforms
};

// 15 cameras on a ring 1200 mm from the origin, looking at it; the mask of each view a disc of 150 px at the
// image centre (its exact distance transform).
const Scene& scene() {
  static const Scene s = [] {
    Scene s;
    for (uint32_t v = 0; v < kViews; ++v) {
      const double a = 2 * M_PI * v / kViews, e = 0.4 + 0.3 * (v % 3);
      // Camera centre C on the ring; axes: z towards the origin, x horizontal.
      const double C[3] = {1200 * std::cos(a) * std::cos(e), 1200 * std::sin(a) * std::cos(e), 1200 * std::sin(e)};
      double z[3] = {-C[0] / 1200, -C[1] / 1200, -C[2] / 1200}, x[3] = {-std::sin(a), std::cos(a), 0}, y[3];
      y[0] = z[1] * x[2] - z[2] * x[1], y[1] = z[2] * x[0] - z[0] * x[2], y[2] = z[0] * x[1] - z[1] * x[0];
      const double R[9] = {x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]};
      double t[3];
      for (int i = 0; i < 3; ++i) t[i] = -(R[3 * i] * C[0] + R[3 * i + 1] * C[1] + R[3 * i + 2] * C[2]);
      const double K[9] = {1800, 0, 719.5, 0, 1800, 539.5, 0, 0, 1}, d[5] = {-0.1, 0.01, 0, 0, 0};
      float rec[kSilhouetteCameraFloats];
      ref::silhouette_camera_record(K, d, R, t, kW, kH, uint32_t(s.dt.size()), rec);
      s.cameras1.insert(s.cameras1.end(), rec, rec + kSilhouetteCameraFloats);
      for (uint32_t py = 0; py < kH; ++py)
        for (uint32_t px = 0; px < kW; ++px)
          s.dt.push_back(float(std::max(0.0, std::hypot(px - 719.5, py - 539.5) - 150)));
    }
    return s;
  }();
  return s;
}

void silhouette_loss(benchmark::State& state, const char* backend) {
  const uint32_t frames = uint32_t(state.range(0));
  const Scene& s = scene();
  std::vector<float> cams;
  for (uint32_t f = 0; f < frames; ++f) cams.insert(cams.end(), s.cameras1.begin(), s.cameras1.end());
  auto be = bench::backend(backend);
  Tensor tc = be->tensor(cams), dt = be->tensor(s.dt), x = be->tensor(random_vector(size_t(3) * kPoints * frames, 4, -120, 120)),
         loss = be->tensor(2 * frames), grad = be->tensor(size_t(3) * kPoints * frames);
  const SilhouetteLossOp op{frames, kPoints, kViews};
  be->silhouette_loss(op, tc, dt, x, loss, grad);
  be->finish();
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) {
    be->silhouette_loss(op, tc, dt, x, loss, grad);
    be->finish();
  }
  state.counters["frames/s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["frames/cpu-s"] = double(frames) * state.iterations() / (bench::process_cpu_seconds() - cpu0);
}
}  // namespace

BENCHMARK_CAPTURE(silhouette_loss, vk, "vk")->Arg(1)->Arg(64)->Arg(1024)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(silhouette_loss, ref, "ref")->Arg(1)->Arg(64)->Arg(1024)->UseRealTime()->Unit(benchmark::kMillisecond);
