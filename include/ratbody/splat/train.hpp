// Training GaussianRat (Gaussians bound to the dense surface, issue 18) and the one-scene baseline (free 3DGS
// Gaussians on one frame), with the rasteriser of splat/rasterize.hpp on either backend.
//
// One iteration: one training view (the views in a seeded random order, reshuffled each pass; the order of pass e
// comes from (seed, e) alone, so a resumed run needs no random state); its frame's mesh and pose give the world
// Gaussians (binding, host double precision); render; L = 0.8·L1 + 0.2·(1 − SSIM) against the view's image;
// render_backward; binding backward; one Adam step per parameter field with the backend's `adamw` op (weight decay
// 0). Learning rates: the place fields (bary, offset, free means) decay exponentially from lr to lr·final_fraction
// over the iterations (3DGS's schedule), the others are constant. Densification every `every` iterations in
// [from, until): the Gaussians whose mean world-space position gradient is in the top `grow_fraction` are
// cloned (small ones) or split in two at 1/1.6 of the size (large ones); Gaussians below `prune_opacity` are
// removed, except that each face keeps its most opaque Gaussian. New Gaussians start with zero Adam moments.
// The decisions are the host's; the new parameter and moment arrays are written on the backend by splat_compact
// (a scan of survivor and child flags, ops.hpp SplatCompactOp): survivors in order, then the children in their
// parents' order.
// Optionally (SplatDensify::opacity_reset_every) the opacities are reset to a low value now and then, as 3DGS.
//
// Parameters and Adam moments are float32 (the checkpoint's dtype), so a checkpoint holds the whole state:
// training k iterations, saving, loading and training m more gives the bytes of k + m iterations straight.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ratbody/backend.hpp"
#include "ratbody/splat/binding.hpp"
#include "ratbody/splat/free_gaussians.hpp"
#include "ratbody/splat/rasterize.hpp"

namespace ratbody::splat {

// One frame's surface (world mm, S̃'s connectivity) and pose features P̂ (pose_features()). The free baseline
// ignores both.
struct SplatFrame {
  Eigen::MatrixXd vertices;
  Eigen::VectorXd pose;
};

// One training or test image: the frame it shows, the undistorted camera, the image (height·width·3 in [0, 1]).
struct SplatView {
  int frame = 0;
  PinholeCamera camera;
  std::vector<float> image;
  std::string name;  // for messages: session/camera/frame
};

struct SplatLearningRates {
  // Bound.
  double bary = 0.01, offset = 0.05, pose_weights = 0.01;
  // Free.
  double means = 0.05;  // mm
  // Both.
  double log_scale = 0.01, rotation = 0.002, opacity = 0.05, colour = 0.01;
  // Degree-1 SH coefficients (when the Gaussians have sh1): 3DGS's ratio of the view-dependent to the DC colour's
  // change per step (f_rest at 1/20 of f_dc's rate, times C1/C0) on our colour rate, in coefficient units:
  // 0.01 · (1/20) · (C1/C0) / C1 ≈ 0.0018.
  double sh1 = 0.0018;
  double final_fraction = 0.01;  // the place fields' rate at the last iteration, as a fraction of the first
};

struct SplatDensify {
  int from = 200, until = 0, every = 100;  // until 0: half the iterations
  double grow_fraction = 0.05;             // share of the Gaussians cloned or split each round
  double split_size = 0.02;                // world standard deviation (mm) above which a Gaussian is split,
                                           // as a fraction of the frames' extent
  double prune_opacity = 0.005;
  int max_gaussians = 200000;
  bool enabled = true;
  // 3DGS's opacity reset: every `opacity_reset_every` iterations (0: never) before `until`, each opacity is
  // lowered to at most `opacity_reset_value` and the opacity field's Adam moments are zeroed, so Gaussians that
  // the views do not need fade out and are pruned by the following rounds.
  int opacity_reset_every = 0;
  double opacity_reset_value = 0.01;
};

struct SplatTrainOptions {
  int iterations = 2000;
  SplatLearningRates lr;
  SplatDensify densify;
  RenderOptions render;
  SsimOptions loss;
  std::uint64_t seed = 1;
};

struct SplatStep {
  int iteration = 0;  // after the step (1 after the first)
  double loss = 0, l1 = 0, ssim = 0, psnr = 0;
  int gaussians = 0;
  bool densified = false;
  bool opacity_reset = false;
};

// What a Gaussians file holds without the optimiser (eval, render, export).
struct SplatModel {
  bool bound = true;
  BoundGaussians gaussians;  // bound
  FreeGaussians free;        // not bound
  int mesh_vertices = 0, mesh_faces = 0;
  std::uint64_t mesh_hash = 0;  // of the faces' vertex ids (FNV-1a over the int32 words)
  int iteration = 0;
  std::array<float, 3> background{0, 0, 0};  // the render background it was trained with
  // World Gaussians of a frame; InputError naming the file when the mesh does not match the one trained on.
  WorldGaussians world(const Eigen::MatrixXi& F, const SplatFrame& frame) const;
};
std::uint64_t faces_hash(const Eigen::MatrixXi& F);
// InputError naming the file (not a Gaussians file, fields missing or of the wrong shape, ...).
SplatModel load_splat_model(const std::string& path);

class SplatTrainer {
 public:
  // GaussianRat: Gaussians bound to faces F of a mesh with `vertices` vertices.
  SplatTrainer(Backend& backend, const Eigen::MatrixXi& F, int vertices, const BoundGaussians& init,
               const SplatTrainOptions& options);
  // The one-scene baseline: free Gaussians.
  SplatTrainer(Backend& backend, const FreeGaussians& init, const SplatTrainOptions& options);
  // Resumes from a checkpoint written by save(); `F` must be the faces it was trained on (bound files;
  // InputError naming the file otherwise). Seed and background are the file's; options.iterations may differ.
  static SplatTrainer resume(Backend& backend, const std::string& path, const Eigen::MatrixXi& F,
                             const SplatTrainOptions& options);
  ~SplatTrainer();
  SplatTrainer(SplatTrainer&&) noexcept;

  // One iteration on views[order(iteration)] with its frame from `frames`.
  SplatStep step(const std::vector<SplatFrame>& frames, const std::vector<SplatView>& views);
  int iteration() const;
  int size() const;
  bool bound() const;
  int sh_degree() const;  // 1 when the Gaussians have sh1 (view-dependent colour), else 0
  SplatModel model() const;
  WorldGaussians world(const SplatFrame& frame) const;
  // Parameters, Adam moments, step, densification statistics, seed, background; temporary name, then rename.
  void save(const std::string& path) const;

  struct State;  // opaque
  explicit SplatTrainer(std::unique_ptr<State> s);

 private:
  std::unique_ptr<State> s_;
};

// Renders world Gaussians through `camera` (the rasteriser on `backend`): height·width·3.
std::vector<float> render_image(Backend& backend, const PinholeCamera& camera, const WorldGaussians& w,
                                const RenderOptions& options = {});

// A render with its coverage and depth: alpha = 1 − the transmittance left (height·width), depth the
// alpha-normalised expected camera depth z (mm) of the blended Gaussians' means (a second render with each
// Gaussian's colour set to its mean's z and a black background, divided by alpha; 0 where alpha < 1/255).
struct RenderedView {
  std::vector<float> rgb, alpha, depth;
};
RenderedView render_view(Backend& backend, const PinholeCamera& camera, const WorldGaussians& w,
                         const RenderOptions& options = {}, bool with_depth = true);

// Peak signal-to-noise ratio (images in [0, 1]) over the pixels of the box [x0, x1) × [y0, y1) (whole image
// when the box is empty), and the mean SSIM there (the box cut out, then ssim_loss's SSIM on the cut-out).
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};
double psnr(const std::vector<float>& image, const std::vector<float>& target, int width, int height, Box box = {});
double ssim(Backend& backend, const std::vector<float>& image, const std::vector<float>& target, int width,
            int height, Box box = {});
// The bounding box of the mask's non-zero pixels grown by `margin` pixels on each side, clipped to the image;
// empty when the mask is empty.
Box mask_box(const std::vector<float>& mask, int width, int height, int margin);

}  // namespace ratbody::splat
