// The rasteriser as a composition of the backend's splat operations (include/ratbody/splat/rasterize.hpp).
#include "ratbody/splat/rasterize.hpp"

#include <algorithm>
#include <bit>
#include <stdexcept>
#include <string>

namespace ratbody::splat {
namespace {

SplatCamera to_op(const PinholeCamera& c) {
  SplatCamera s;
  s.width = c.width, s.height = c.height;
  s.fx = c.fx, s.fy = c.fy, s.cx = c.cx, s.cy = c.cy;
  for (int i = 0; i < 9; ++i) s.R[i] = c.R[i];
  for (int i = 0; i < 3; ++i) s.t[i] = c.t[i];
  s.near = c.near;
  s.clamp_x = c.clamp_x, s.clamp_y = c.clamp_y;
  return s;
}

void need(const char* fn, const Tensor& t, uint64_t n, const char* what, const Backend& be) {
  if (!t) throw std::invalid_argument(std::string(fn) + ": " + what + " is empty");
  if (t.backend() != &be) throw std::invalid_argument(std::string(fn) + ": " + what + " belongs to another backend");
  if (t.size() != n)
    throw std::invalid_argument(std::string(fn) + ": " + what + " holds " + std::to_string(t.size()) + " values, needs " +
                                std::to_string(n));
}

void check(const char* fn, Backend& be, const PinholeCamera& cam, const GaussiansWorld& g) {
  if (cam.width == 0 || cam.height == 0)
    throw std::invalid_argument(std::string(fn) + ": camera width and height must be positive (got " +
                                std::to_string(cam.width) + "x" + std::to_string(cam.height) + ")");
  if (uint64_t(to_op(cam).tiles()) > 32768)
    throw std::invalid_argument(std::string(fn) + ": camera " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                                " has more than 32768 tiles of 16x16");
  need(fn, g.means, 3ull * g.n, "means", be);
  need(fn, g.covs, 6ull * g.n, "covs", be);
  need(fn, g.opacity, g.n, "opacity", be);
  need(fn, g.colour, 3ull * g.n, "colour", be);
  if (g.sh1) need(fn, g.sh1, 9ull * g.n, "sh1", be);
}

SplatShColourOp sh_op(const PinholeCamera& cam, uint32_t n) {
  SplatShColourOp op;
  op.n = n;
  const std::array<double, 3> c = camera_centre(cam);
  for (int k = 0; k < 3; ++k) op.centre[k] = c[k];
  return op;
}

// Slots hold 12 floats per intersection in one buffer (lavapipe: at most 128 MiB per binding).
constexpr uint64_t kMaxIntersections = (uint64_t(128) << 20) / (kSplatRecordFloats * 4) - 4;

uint32_t max_tile_len(Backend& be, const Tensor& ranges) {
  const std::vector<uint32_t> r = be.read_u32(ranges);
  uint32_t m = 0;
  for (size_t t = 0; t + 1 < r.size(); t += 2) m = std::max(m, r[t + 1] - r[t]);
  return m;
}

SplatRasterizeOp raster_op(const PinholeCamera& cam, const RenderOptions& opt, uint32_t m, uint32_t max_len) {
  SplatRasterizeOp op;
  op.width = cam.width, op.height = cam.height, op.intersections = m, op.max_tile_len = max_len;
  for (int k = 0; k < 3; ++k) op.background[k] = opt.background[k];
  return op;
}

}  // namespace

std::array<double, 3> camera_centre(const PinholeCamera& c) {
  std::array<double, 3> o{};
  for (int k = 0; k < 3; ++k) o[k] = -(c.R[k] * c.t[0] + c.R[3 + k] * c.t[1] + c.R[6 + k] * c.t[2]);
  return o;
}

PinholeCamera with_image_clamp(PinholeCamera c) {
  c.clamp_x = splat_image_clamp(c.width, c.fx, c.cx);
  c.clamp_y = splat_image_clamp(c.height, c.fy, c.cy);
  return c;
}

RenderOutput render(Backend& be, const PinholeCamera& camera, const GaussiansWorld& g, const RenderOptions& options) {
  check("render", be, camera, g);
  const SplatCamera cam = to_op(camera);
  const uint32_t n = g.n, tiles = cam.tiles(), np = camera.width * camera.height;
  RenderOutput out;
  const size_t n1 = std::max<uint32_t>(n, 1);
  out.projected = be.tensor(kSplatRecordFloats * n1);
  out.rect = be.tensor(4 * n1);
  out.tile_count = be.tensor(n1);
  out.depth_order = be.tensor(n1);
  out.offsets = be.tensor(n1 + 1);
  Tensor key = be.tensor(n1), sorted_key = be.tensor(n1);
  if (n > 0 && g.sh1) {
    out.view_colour = be.tensor(3 * n1);
    be.splat_sh_colour(sh_op(camera, n), g.means, g.colour, g.sh1, out.view_colour);
  }
  if (n > 0) {
    be.splat_project({n, cam}, g.means, g.covs, g.opacity, g.sh1 ? out.view_colour : g.colour, out.projected, out.rect,
                     key, out.tile_count);
    be.splat_sort({n, 32}, key, nullptr, sorted_key, out.depth_order);
  }
  be.splat_scan({n}, out.tile_count, n > 0 ? &out.depth_order : nullptr, out.offsets);
  const uint32_t m = be.read_u32(out.offsets.slice(n, 1))[0];
  if (m > kMaxIntersections)
    throw std::invalid_argument("render: " + std::to_string(m) + " Gaussian-tile intersections, more than the " +
                                std::to_string(kMaxIntersections) + " one render holds");
  out.intersections = m;
  const size_t m1 = std::max<uint32_t>(m, 1);
  Tensor tile = be.tensor(m1), gaussian = be.tensor(m1), sorted_tile = be.tensor(m1), sorted_value = be.tensor(m1);
  out.sorted_gaussian = be.tensor(m1);
  out.slot_of = be.tensor(m1);
  out.tile_ranges = be.tensor(2 * size_t(tiles));
  if (m > 0) {
    be.splat_expand({n, cam.tiles_x(), m}, out.rect, out.depth_order, out.offsets, tile, gaussian);
    be.splat_sort({m, uint32_t(std::max(1, int(std::bit_width(tiles - 1))))}, tile, nullptr, sorted_tile, sorted_value);
  }
  be.splat_tile_ranges({m, tiles}, sorted_tile, sorted_value, gaussian, out.tile_ranges, out.sorted_gaussian, out.slot_of);
  const uint32_t max_len = m > 0 ? max_tile_len(be, out.tile_ranges) : 0;
  out.max_tile_len = max_len;
  out.image = be.tensor(3 * size_t(np));
  out.final_T = be.tensor(np);
  out.last_contributor = be.tensor(np);
  be.splat_rasterize(raster_op(camera, options, m, max_len), out.projected, out.tile_ranges, out.sorted_gaussian,
                     out.image, out.final_T, out.last_contributor);
  return out;
}

GaussianGrads render_backward(Backend& be, const PinholeCamera& camera, const GaussiansWorld& g,
                              const RenderOptions& options, const RenderOutput& fw, const Tensor& d_image) {
  check("render_backward", be, camera, g);
  const SplatCamera cam = to_op(camera);
  const uint32_t n = g.n, m = fw.intersections, np = camera.width * camera.height;
  need("render_backward", d_image, 3ull * np, "d_image", be);
  need("render_backward", fw.image, 3ull * np, "forward.image", be);
  need("render_backward", fw.final_T, np, "forward.final_T", be);
  need("render_backward", fw.last_contributor, np, "forward.last_contributor", be);
  need("render_backward", fw.tile_ranges, 2ull * cam.tiles(), "forward.tile_ranges", be);
  if (!fw.projected || fw.projected.size() < uint64_t(kSplatRecordFloats) * n || !fw.slot_of || fw.slot_of.size() < m)
    throw std::invalid_argument("render_backward: forward does not belong to these Gaussians (" + std::to_string(n) + ")");
  GaussianGrads out;
  const size_t n1 = std::max<uint32_t>(n, 1);
  out.means = be.tensor(3 * n1), out.covs = be.tensor(6 * n1), out.opacity = be.tensor(n1), out.colour = be.tensor(3 * n1);
  if (g.sh1) out.sh1 = be.tensor(9 * n1);
  if (n == 0) return out;
  Tensor slots = be.tensor(kSplatRecordFloats * size_t(std::max<uint32_t>(m, 1)));
  Tensor grad2d = be.tensor(kSplatRecordFloats * size_t(n));
  if (fw.max_tile_len > m) throw std::invalid_argument("render_backward: forward.max_tile_len exceeds its intersections");
  be.splat_rasterize_backward(raster_op(camera, options, m, fw.max_tile_len), fw.projected, fw.tile_ranges, fw.sorted_gaussian,
                              fw.final_T, fw.last_contributor, d_image, slots);
  be.splat_gather({n, m}, fw.depth_order, fw.offsets, fw.slot_of, slots, grad2d);
  if (!g.sh1) {
    be.splat_project_backward({n, cam}, g.means, g.covs, fw.tile_count, grad2d, out.means, out.covs, out.opacity,
                              out.colour);
    return out;
  }
  // Through the view colour: the projection's gradient of it, then the SH backward (which adds to out.means).
  Tensor d_view = be.tensor(3 * n1);
  be.splat_project_backward({n, cam}, g.means, g.covs, fw.tile_count, grad2d, out.means, out.covs, out.opacity, d_view);
  be.splat_sh_colour_backward(sh_op(camera, n), g.means, g.colour, g.sh1, d_view, out.colour, out.sh1, out.means);
  return out;
}

SsimLoss ssim_loss(Backend& be, uint32_t width, uint32_t height, const Tensor& image, const Tensor& target,
                   const SsimOptions& options) {
  if (width == 0 || height == 0)
    throw std::invalid_argument("ssim_loss: width and height must be positive (got " + std::to_string(width) + "x" +
                                std::to_string(height) + ")");
  const uint64_t n = 3ull * width * height;
  need("ssim_loss", image, n, "image", be);
  need("ssim_loss", target, n, "target", be);
  SsimLoss out;
  out.d_image = be.tensor(n);
  Tensor sums = be.tensor(2);
  be.splat_ssim({width, height, options.l1_weight}, image, target, sums, &out.d_image);
  const std::vector<float> s = be.read(sums);
  out.l1 = double(s[0]) / double(n);
  out.ssim = double(s[1]) / double(n);
  out.value = options.l1_weight * out.l1 + (1.0 - options.l1_weight) * (1.0 - out.ssim);
  return out;
}

}  // namespace ratbody::splat
