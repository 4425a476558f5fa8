// The rasteriser's cut-offs (what 3DGS does, and so shaders/splat_project.comp and splat_rasterize*.comp): a
// Gaussian is skipped at a pixel where α = o e^power < 1/255 and its tile box is the ellipse where α ≥ 1/255;
// α is clamped at 0.99; blending stops before T would drop below 1e-4. The image jumps where one of them changes
// its decision, so central differences of the loss see terms the analytic gradient (the derivative with every
// decision held) does not (docs/gaussianrat.md, "Gradients and the cut-offs").
//
// The references take them as a parameter so a test can switch them off (SplatCutoffs::none(): every Gaussian
// on every tile and pixel, no clamp, no stop; the image is then a smooth function of the Gaussians) and check
// the whole chain's gradient against central differences exactly; the backends always use the defaults.
#pragma once

namespace ratbody::ref {

inline constexpr double kSplatAlphaMin = 1.0 / 255.0, kSplatAlphaMax = 0.99, kSplatTMin = 1e-4;

struct SplatCutoffs {
  double alpha_min = kSplatAlphaMin;  // skip below; its ellipse is the tile box (0: every tile, no opacity culling)
  double alpha_max = kSplatAlphaMax;  // clamp (1: none, for o < 1)
  double t_min = kSplatTMin;          // stop before T·(1 − α) < t_min (0: never)
  static SplatCutoffs none() { return {0.0, 1.0, 0.0}; }
};

}  // namespace ratbody::ref
