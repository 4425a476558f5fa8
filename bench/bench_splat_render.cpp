// GaussianRat's rasteriser: forward (splat::render) and forward + backward (render_backward) at 640×480 with 30k
// and 100k Gaussians, vk against ref; and the SSIM loss with its gradient at 640×480. Scenes are seeded random
// Gaussians of 1–6 mm at 150–600 mm in front of a 600-px-focal camera (like tests/test_splat_scene.hpp). The _sh1
// rows give the Gaussians degree-1 SH colour (sh1 in ±0.3): splat_sh_colour before the projection and its backward
// after the projection's.
//   ratbody_bench --benchmark_filter=splat
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"
#include "ratbody/splat/rasterize.hpp"

using namespace ratbody;

namespace {

struct Scene {
  splat::PinholeCamera cam;
  std::vector<float> means, covs, opacity, colour;
};

Scene scene(uint32_t n) {
  Scene s;
  s.cam.width = 640, s.cam.height = 480, s.cam.fx = s.cam.fy = 600, s.cam.cx = 319.5, s.cam.cy = 239.5;
  s.cam.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::mt19937_64 rng(n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (uint32_t i = 0; i < n; ++i) {
    const double z = 150 + 450 * u(rng), px = 640 * u(rng), py = 480 * u(rng);
    s.means.insert(s.means.end(), {float((px - 319.5) / 600 * z), float((py - 239.5) / 600 * z), float(z)});
    const double a = 1 + 5 * u(rng), b = 1 + 5 * u(rng), c = 1 + 5 * u(rng), r = 0.5 * (u(rng) - 0.5);
    // diag(a², b², c²) with a small xy correlation
    s.covs.insert(s.covs.end(), {float(a * a), float(r * a * b), 0.0f, float(b * b), 0.0f, float(c * c)});
    s.opacity.push_back(float(0.05 + 0.9 * u(rng)));
    s.colour.insert(s.colour.end(), {float(u(rng)), float(u(rng)), float(u(rng))});
  }
  return s;
}

void splat_render(benchmark::State& state, const char* name, bool backward, bool sh = false) {
  const uint32_t n = uint32_t(state.range(0));
  const Scene s = scene(n);
  auto be = bench::backend(name);
  splat::GaussiansWorld g{n, be->tensor(s.means), be->tensor(s.covs), be->tensor(s.opacity), be->tensor(s.colour)};
  if (sh) g.sh1 = be->tensor(random_vector(9 * size_t(n), 7, -0.3f, 0.3f));
  Tensor d = be->tensor(random_vector(3 * 640 * 480, 5, -1e-3f, 1e-3f));
  uint32_t m = 0;
  auto once = [&] {
    const auto out = splat::render(*be, s.cam, g);
    m = out.intersections;
    if (backward) {
      const auto gr = splat::render_backward(*be, s.cam, g, {}, out, d);
      be->read(gr.opacity.slice(0, 1));
    } else {
      be->read(out.image.slice(0, 1));
    }
  };
  once();
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) once();
  state.counters["fps"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["cpu_s_per_frame"] = (bench::process_cpu_seconds() - cpu0) / double(state.iterations());
  state.counters["intersections"] = m;
}

void splat_ssim(benchmark::State& state, const char* name) {
  auto be = bench::backend(name);
  Tensor x = be->tensor(random_vector(3 * 640 * 480, 1, 0.0f, 1.0f)), y = be->tensor(random_vector(3 * 640 * 480, 2, 0.0f, 1.0f));
  splat::ssim_loss(*be, 640, 480, x, y);
  const double cpu0 = bench::process_cpu_seconds();
  for (auto _ : state) splat::ssim_loss(*be, 640, 480, x, y);
  state.counters["fps"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["cpu_s_per_frame"] = (bench::process_cpu_seconds() - cpu0) / double(state.iterations());
}

}  // namespace

BENCHMARK_CAPTURE(splat_render, forward_vk, "vk", false)->Arg(30000)->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_render, forward_ref, "ref", false)->Arg(30000)->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_render, forward_backward_vk, "vk", true)->Arg(30000)->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_render, forward_backward_ref, "ref", true)->Arg(30000)->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_render, forward_backward_sh1_vk, "vk", true, true)->Arg(30000)->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_render, forward_backward_sh1_ref, "ref", true, true)->Arg(30000)->Arg(100000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_ssim, vk, "vk")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_ssim, ref, "ref")->UseRealTime()->Unit(benchmark::kMillisecond);
