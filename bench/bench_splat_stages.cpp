// GaussianRat's rasteriser stage by stage, vk against ref: each Backend operation of the chain that
// splat/rasterize.cpp composes, timed alone on 30k Gaussians at 640×480 (the scene of bench_splat_render.cpp),
// its inputs made once by the stages before it on the same backend. One row per kernel, named after its shader
// (shaders/<row>.comp); splat_sort runs splat_sort_count and splat_sort_scatter per 4-bit digit (the depth sort:
// 32 bits). The whole chain is bench_splat_render.cpp's splat_render rows.
//   ratbody_bench --benchmark_filter='splat_stage'
#include <benchmark/benchmark.h>

#include <algorithm>
#include <bit>
#include <random>

#include "bench/bench_context.hpp"
#include "ratbody/check.hpp"

using namespace ratbody;

namespace {

enum class Stage { sh_colour, sh_colour_backward, project, project_backward, sort, scan, expand, tile_ranges,
                   rasterize, rasterize_backward, gather };

void splat_stage(benchmark::State& state, const char* backend, Stage stage) {
  const uint32_t n = 30000, W = 640, H = 480, np = W * H;
  auto be = bench::backend(backend);
  SplatCamera cam;
  cam.width = W, cam.height = H, cam.fx = cam.fy = 600, cam.cx = 319.5, cam.cy = 239.5;
  std::mt19937_64 rng(n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<float> means, covs, opacity, colour;
  for (uint32_t i = 0; i < n; ++i) {
    const double z = 150 + 450 * u(rng), px = 640 * u(rng), py = 480 * u(rng);
    means.insert(means.end(), {float((px - 319.5) / 600 * z), float((py - 239.5) / 600 * z), float(z)});
    const double a = 1 + 5 * u(rng), b = 1 + 5 * u(rng), c = 1 + 5 * u(rng), r = 0.5 * (u(rng) - 0.5);
    covs.insert(covs.end(), {float(a * a), float(r * a * b), 0.0f, float(b * b), 0.0f, float(c * c)});
    opacity.push_back(float(0.05 + 0.9 * u(rng)));
    colour.insert(colour.end(), {float(u(rng)), float(u(rng)), float(u(rng))});
  }
  Tensor tm = be->tensor(means), tc = be->tensor(covs), to = be->tensor(opacity), tcol = be->tensor(colour);
  Tensor sh1 = be->tensor(random_vector(9 * size_t(n), 7, -0.3f, 0.3f)), view = be->tensor(3 * n);
  const SplatShColourOp sh{n, {0, 0, 0}};
  Tensor proj = be->tensor(size_t(kSplatRecordFloats) * n), rect = be->tensor(4 * n), key = be->tensor(n),
         count = be->tensor(n), sorted_key = be->tensor(n), order = be->tensor(n), offsets = be->tensor(n + 1);
  be->splat_sh_colour(sh, tm, tcol, sh1, view);
  be->splat_project({n, cam}, tm, tc, to, tcol, proj, rect, key, count);
  be->splat_sort({n, 32}, key, nullptr, sorted_key, order);
  be->splat_scan({n}, count, &order, offsets);
  const uint32_t m = be->read_u32(offsets.slice(n, 1))[0], tiles = cam.tiles();
  const uint32_t bits = std::max(1, int(std::bit_width(tiles - 1)));
  Tensor tile = be->tensor(m), gaussian = be->tensor(m), sorted_tile = be->tensor(m), sorted_value = be->tensor(m),
         ranges = be->tensor(2 * tiles), sorted_gaussian = be->tensor(m), slot_of = be->tensor(m);
  be->splat_expand({n, cam.tiles_x(), m}, rect, order, offsets, tile, gaussian);
  be->splat_sort({m, bits}, tile, nullptr, sorted_tile, sorted_value);
  be->splat_tile_ranges({m, tiles}, sorted_tile, sorted_value, gaussian, ranges, sorted_gaussian, slot_of);
  const std::vector<uint32_t> r = be->read_u32(ranges);
  SplatRasterizeOp raster;
  raster.width = W, raster.height = H, raster.intersections = m;
  for (uint32_t t = 0; t < tiles; ++t) raster.max_tile_len = std::max(raster.max_tile_len, r[2 * t + 1] - r[2 * t]);
  Tensor image = be->tensor(3 * np), final_T = be->tensor(np), last = be->tensor(np);
  be->splat_rasterize(raster, proj, ranges, sorted_gaussian, image, final_T, last);
  Tensor d_image = be->tensor(random_vector(3 * np, 5, -1e-3f, 1e-3f)), slots = be->tensor(size_t(kSplatRecordFloats) * m);
  be->splat_rasterize_backward(raster, proj, ranges, sorted_gaussian, final_T, last, d_image, slots);
  Tensor grad2d = be->tensor(size_t(kSplatRecordFloats) * n), d_means = be->tensor(3 * n), d_covs = be->tensor(6 * n),
         d_opacity = be->tensor(n), d_colour = be->tensor(3 * n), d_sh1 = be->tensor(9 * n);
  be->splat_gather({n, m}, order, offsets, slot_of, slots, grad2d);
  be->fill(d_means, 0.0f);
  be->fill(d_colour, 0.0f);
  be->finish();
  for (auto _ : state) {
    switch (stage) {
      case Stage::sh_colour: be->splat_sh_colour(sh, tm, tcol, sh1, view); break;
      case Stage::sh_colour_backward: be->splat_sh_colour_backward(sh, tm, tcol, sh1, d_colour, view, d_sh1, d_means); break;
      case Stage::project: be->splat_project({n, cam}, tm, tc, to, tcol, proj, rect, key, count); break;
      case Stage::project_backward:
        be->splat_project_backward({n, cam}, tm, tc, count, grad2d, d_means, d_covs, d_opacity, d_colour);
        break;
      case Stage::sort: be->splat_sort({n, 32}, key, nullptr, sorted_key, order); break;
      case Stage::scan: be->splat_scan({n}, count, &order, offsets); break;
      case Stage::expand: be->splat_expand({n, cam.tiles_x(), m}, rect, order, offsets, tile, gaussian); break;
      case Stage::tile_ranges:
        be->splat_tile_ranges({m, tiles}, sorted_tile, sorted_value, gaussian, ranges, sorted_gaussian, slot_of);
        break;
      case Stage::rasterize: be->splat_rasterize(raster, proj, ranges, sorted_gaussian, image, final_T, last); break;
      case Stage::rasterize_backward:
        be->splat_rasterize_backward(raster, proj, ranges, sorted_gaussian, final_T, last, d_image, slots);
        break;
      case Stage::gather: be->splat_gather({n, m}, order, offsets, slot_of, slots, grad2d); break;
    }
    be->finish();
  }
  state.counters["intersections"] = m;
}

}  // namespace

// Written out (no macro): tests/test_kernel_names.cpp finds each kernel's row by its name in these lines.
BENCHMARK_CAPTURE(splat_stage, splat_sh_colour_vk, "vk", Stage::sh_colour)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_sh_colour_ref, "ref", Stage::sh_colour)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_sh_colour_backward_vk, "vk", Stage::sh_colour_backward)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_sh_colour_backward_ref, "ref", Stage::sh_colour_backward)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_project_vk, "vk", Stage::project)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_project_ref, "ref", Stage::project)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_project_backward_vk, "vk", Stage::project_backward)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_project_backward_ref, "ref", Stage::project_backward)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_sort_vk, "vk", Stage::sort)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_sort_ref, "ref", Stage::sort)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_scan_vk, "vk", Stage::scan)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_scan_ref, "ref", Stage::scan)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_expand_vk, "vk", Stage::expand)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_expand_ref, "ref", Stage::expand)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_tile_ranges_vk, "vk", Stage::tile_ranges)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_tile_ranges_ref, "ref", Stage::tile_ranges)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_rasterize_vk, "vk", Stage::rasterize)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_rasterize_ref, "ref", Stage::rasterize)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_rasterize_backward_vk, "vk", Stage::rasterize_backward)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_rasterize_backward_ref, "ref", Stage::rasterize_backward)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_gather_vk, "vk", Stage::gather)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(splat_stage, splat_gather_ref, "ref", Stage::gather)->UseRealTime()->Unit(benchmark::kMillisecond);
