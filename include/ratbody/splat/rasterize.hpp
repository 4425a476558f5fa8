// GaussianRat's rasteriser: 3D Gaussians in world space rendered through an undistorted pinhole camera, and the
// backward of the render down to the Gaussians' means, covariances, opacities and colours; plus the photometric
// loss 0.8·L1 + 0.2·(1 − SSIM) with its gradient. Every stage is a Backend operation (a GLSL kernel on `vk`, its
// double-precision twin in kernels_ref/splat_*.hpp on `ref`); the results are bitwise reproducible on `vk`
// (no float atomics: docs/kernels.md, "Splat kernels").
//
//   auto be = ratbody::make_backend("vk");
//   splat::GaussiansWorld g{n, be->tensor(means), be->tensor(covs), be->tensor(opacity), be->tensor(colour)};
//   splat::RenderOutput out = splat::render(*be, camera, g, {});
//   splat::SsimLoss loss = splat::ssim_loss(*be, camera.width, camera.height, out.image, target);
//   splat::GaussianGrads grads = splat::render_backward(*be, camera, g, {}, out, loss.d_image);
//
// Stages (one name each across shader, reference, test and benchmark):
//   splat_project    EWA projection: x_c = R X + t, Σ' = J R Σ Rᵀ Jᵀ + 0.3 I (J with x/z, y/z clamped to the full
//                    image's extent widened by 15 % each side, ±1.3·tan(half fov) when centred: PinholeCamera::
//                    clamp_x), conic Σ'⁻¹, opacity-aware box (o·exp(−½ d²) ≥ 1/255), tiles it
//                    touches; culled (count 0) when z < near, det Σ' ≤ 0, o ≤ 1/255 or off screen.
//   splat_scan       exclusive scan of the tile counts in depth order (offsets of each Gaussian's intersections).
//   splat_sort       stable LSD radix sort (4-bit digits, ranks by scans): Gaussians by depth bits, then the
//                    expanded (tile, Gaussian) intersections by tile; the order is std::stable_sort's on
//                    (tile, depth bits, id).
//   splat_expand     each Gaussian's intersections, its tiles row-major, in depth order.
//   splat_tile_ranges  each tile's [start, end) in the sorted list.
//   splat_rasterize  per 16×16 tile, front to back: α = min(0.99, o·exp(power)), α < 1/255 skipped, stops
//                    before T would drop below 1e-4; C = Σ c α T + T_final · background.
//   splat_rasterize_backward, splat_gather, splat_project_backward: the backward, each intersection writing its
//                    partial gradients to its own slot, a per-Gaussian gather summing its slots in tile order.
//   splat_sh_colour  (Gaussians with sh1 only) the colour seen from the camera centre, degree-1 SH, clamped at 0;
//                    its backward runs after splat_project_backward.
//   splat_ssim       the loss (separable 11×11 Gaussian window, σ 1.5, zero padding) and its gradient.
// Pixel (px, py) has its centre at image coordinates (px, py) (OpenCV's convention: cx, cy as calibrated).
#pragma once
#include <array>
#include <cstdint>

#include "ratbody/backend.hpp"

namespace ratbody::splat {

inline constexpr uint32_t kTileSize = 16;  // pixels per tile side

// Undistorted pinhole camera, world → camera x_c = R X + t (millimetres), u = fx x/z + cx, v = fy y/z + cy.
struct PinholeCamera {
  uint32_t width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 9> R{};  // row-major
  std::array<double, 3> t{};
  double near = 10.0;  // mm; Gaussians with depth z_c < near are culled
  // The Jacobian clamp's intervals of x/z and y/z (ratbody::splat_image_clamp): those of the full image, so that a
  // crop of it (width/height smaller, cx/cy moved, these kept) renders exactly the full frame's pixels. Empty (the
  // default): this camera's own image's. pinhole_of and CameraView set them (with_image_clamp); they stay right when
  // the camera is moved or its image scaled with pixel centres kept, so crops made by copying the camera keep them.
  SplatClampRange clamp_x, clamp_y;
};

// The camera's centre in world coordinates, −Rᵀ t (mm).
std::array<double, 3> camera_centre(const PinholeCamera& camera);

// The camera with its clamp intervals set from its own image (the full image, before any crop).
PinholeCamera with_image_clamp(PinholeCamera camera);

// n Gaussians in world space, packed float32 tensors of one backend.
struct GaussiansWorld {
  uint32_t n = 0;
  Tensor means;    // 3n  xyz (mm)
  Tensor covs;     // 6n  upper triangle xx xy xz yy yz zz (mm²)
  Tensor opacity;  // n   in (0, 1] (the caller applies the sigmoid; the kernels rely on o ≤ 1)
  Tensor colour;   // 3n  RGB in [0, 1]; with sh1, the colour's DC part (3DGS's 0.5 + C0·f_dc)
  // 9n degree-1 spherical-harmonics coefficients, channel-major (ops.hpp SplatShColourOp); empty: the colour is
  // view-independent. Given, each render first computes the colour seen from its camera (splat_sh_colour).
  Tensor sh1;
};

struct RenderOptions {
  std::array<float, 3> background{0, 0, 0};
};

// The image and what the backward needs. Tensors of the backend that rendered.
struct RenderOutput {
  Tensor image;             // height·width·3, row-major RGB
  Tensor final_T;           // height·width, transmittance left after the last blended Gaussian
  Tensor last_contributor;  // height·width u32 words: 1 + position in `sorted_gaussian` of the last blended
                            // intersection of the pixel (0: none)
  // Saved state.
  uint32_t intersections = 0;  // M, the number of (Gaussian, tile) pairs
  uint32_t max_tile_len = 0;   // the longest tile list
  Tensor projected;        // 12n: per Gaussian mean2d (2), conic a b c (3), opacity, colour (3), depth, 0, 0
  Tensor rect;             // 4n u32: tile box [x0, x1) × [y0, y1) as x0 y0 x1 y1
  Tensor tile_count;       // n u32
  Tensor depth_order;      // n u32: Gaussian ids sorted by depth (stable)
  Tensor offsets;          // n + 1 u32: exclusive scan of tile_count in depth order (offsets[n] = M)
  Tensor tile_ranges;      // 2·tiles u32: [start, end) of each tile (row-major tiles) in the sorted list
  Tensor sorted_gaussian;  // M u32: the Gaussian of each sorted intersection
  Tensor slot_of;          // M u32: for expanded intersection e (depth order), its position in the sorted list
  Tensor view_colour;      // 3n: the colour seen from the camera (splat_sh_colour) when the Gaussians have sh1
};

RenderOutput render(Backend& backend, const PinholeCamera& camera, const GaussiansWorld& gaussians,
                    const RenderOptions& options = {});

// Gradients of a scalar loss, in the layouts of GaussiansWorld: means 3n, covs 6n (the gradient with respect to each
// stored parameter; an off-diagonal parameter sets Σ_ij and Σ_ji together, so its entry is ∂L/∂Σ_ij + ∂L/∂Σ_ji),
// opacity n, colour 3n. Culled Gaussians (behind the near plane, off screen, opacity ≤ 1/255) get zeros.
struct GaussianGrads {
  Tensor means, covs, opacity, colour;
  Tensor sh1;  // 9n when the Gaussians have sh1 (means then include the view direction's part)
};

// The gradient of the loss with respect to the Gaussians given d_image = ∂L/∂image (height·width·3), with the
// RenderOutput of the same camera, Gaussians and options.
GaussianGrads render_backward(Backend& backend, const PinholeCamera& camera, const GaussiansWorld& gaussians,
                              const RenderOptions& options, const RenderOutput& forward, const Tensor& d_image);

// The photometric loss L = 0.8·mean|image − target| + 0.2·(1 − mean SSIM) over height·width·3 values (SSIM per
// channel with an 11×11 Gaussian window, σ = 1.5, C1 = 0.01², C2 = 0.03², zero padding, as 3DGS) and ∂L/∂image.
struct SsimOptions {
  float l1_weight = 0.8f;  // λ: L = λ·L1 + (1 − λ)·(1 − SSIM)
};
struct SsimLoss {
  double value = 0;    // L
  double ssim = 0;     // mean SSIM
  double l1 = 0;       // mean |image − target|
  Tensor d_image;      // ∂L/∂image, height·width·3
};
SsimLoss ssim_loss(Backend& backend, uint32_t width, uint32_t height, const Tensor& image, const Tensor& target,
                   const SsimOptions& options = {});

}  // namespace ratbody::splat
