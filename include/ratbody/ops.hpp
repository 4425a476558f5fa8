// Descriptions of the operations every backend implements (see backend.hpp). Plain data: the same
// description drives the GLSL kernel and its CPU reference.
#pragma once
#include <cstdint>
#include <string>

namespace ratbody {

// C[b] = alpha * op(A[b]) * op(B[b]) + beta * C[b] (+ bias), for b < batch. Row-major.
// op(A) is M x K: A is M x K (lda >= K), or K x M when trans_a (lda >= M). Likewise op(B) is K x N.
// Leading dimensions and batch strides of 0 mean "packed". bias, when given, has N entries added to each row.
struct GemmOp {
  uint32_t M = 0, N = 0, K = 0;
  bool trans_a = false, trans_b = false;
  float alpha = 1.0f, beta = 0.0f;
  uint32_t batch = 1;
  uint32_t lda = 0, ldb = 0, ldc = 0;
  uint64_t stride_a = 0, stride_b = 0, stride_c = 0;

  // The same op with every 0 replaced by its packed value, checked for consistency (throws
  // std::invalid_argument naming the field).
  GemmOp resolved() const;
  // Elements each operand must hold (from offset 0 of its tensor).
  uint64_t extent_a() const;
  uint64_t extent_b() const;
  uint64_t extent_c() const;
  double flops() const { return 2.0 * M * N * K * batch; }
};

// Element-wise operations. x: forward input, dy: gradient of the output.
enum class EwOp : uint32_t {
  add = 0,       // y = a + alpha * b
  mul = 1,       // y = a * b
  scale = 2,     // y = alpha * a
  relu = 3,      // y = max(a, 0)
  relu_bwd = 4,  // y = a > 0 ? b : 0           (a = x, b = dy)
  gelu = 5,      // y = 0.5 a (1 + tanh(sqrt(2/pi) (a + 0.044715 a^3)))   (the tanh form)
  gelu_bwd = 6,  // y = b * d gelu(a) / da     (a = x, b = dy)
};
bool is_binary(EwOp op);
std::string to_string(EwOp op);

// Which axis a reduction sums over: `rows` gives one sum per column (cols outputs), `cols` one per row.
enum class ReduceAxis : uint32_t { rows = 0, cols = 1 };

// Layer normalisation over the last axis of a row-major rows x cols matrix:
//   mean_r = sum_c x / C,  rstd_r = 1 / sqrt(sum_c (x - mean_r)^2 / C + eps),
//   xhat = (x - mean_r) rstd_r,  y = xhat * gamma[c] + beta[c].
// The forward pass saves mean and rstd (one per row) for the backward pass:
//   g = dy * gamma,  dx = rstd (g - mean_c(g) - xhat mean_c(g xhat)),
//   dgamma = sum_r dy xhat,  dbeta = sum_r dy.
struct LayerNormOp {
  uint32_t rows = 0, cols = 0;
  float eps = 1e-5f;
};

// Row-wise softmax of scale * x, numerically stable (the row maximum is subtracted). With a keep mask
// (one row of cols 0/1 flags per group of rows_per_mask consecutive rows, as for the keys of one frame's
// attention heads), entries whose flag is 0 get probability 0; a row with nothing kept is all zeros.
// Backward: dx = scale * y (dy - sum_c dy y).
struct SoftmaxOp {
  uint32_t rows = 0, cols = 0;
  float scale = 1.0f;
  uint32_t rows_per_mask = 1;  // used only when a keep mask is given
};

// One AdamW step (decoupled weight decay, as torch.optim.AdamW), t = step >= 1:
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
//   p = p (1 - lr wd) - lr (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps).
struct AdamWOp {
  float lr = 1e-3f, beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f, weight_decay = 0.0f;
  uint32_t step = 1;
};

// Distances between n predicted and target 3D points (packed xyz), masked, with the gradient of
// scale * sum_i dist_i:  dist_i = mask_i |p_i - t_i|,  grad_i = scale * mask_i (p_i - t_i) / |p_i - t_i|
// (0 where the distance is 0). The masked mean L2 loss L_3D is sum dist / sum mask, with scale = 1 / sum mask.
struct PointL2Op {
  uint32_t n = 0;
  float scale = 1.0f;
};

// L_p, the position-consistency loss (kernels_ref/position_consistency.hpp; the model's side is
// src/model/position_consistency), for `frames` frames of n points, x frames × n × 3: per point j with
// neighbours (a, b, c) and coefficients (w_a, w_b, w_c, η),
//   r_j = x_j − Σ_k w_k x_k − η m,  m = n / √‖n‖,  n = (x_b − x_a) × (x_c − x_a),  dist_j = ‖r_j‖ (frames × n),
// and grad = scale · ∂(Σ_j dist_j)/∂x (frames × n × 3), summed per point over its users list (no atomics).
struct PositionConsistencyOp {
  uint32_t frames = 0, n = 0;
  float scale = 1.0f;
};

// L_s, the silhouette loss (kernels_ref/silhouette_loss.hpp; the model's side is src/model/silhouette_loss), for
// `frames` frames of n points seen by `views` cameras each, x frames × n × 3 (world mm). Camera record (b, v)
// (kSilhouetteCameraFloats floats at (b views + v) · 28, layout in kernels_ref/silhouette_loss.hpp) holds the
// Anipose/OpenCV camera, its image size and where its distance transform starts in the dt tensor (a record
// of width 0 is an empty slot). Per frame: loss[2 b] = Σ D_v(π_v(x_j)) over the (point, view) pairs in front
// of the camera, loss[2 b + 1] = their number, and grad = ∂(sum / count)/∂x (0 when count is 0). Sums in a
// fixed order (per point over views, then per frame over points in 64 strided partial sums and a tree).
inline constexpr uint32_t kSilhouetteCameraFloats = 28;
// Packs one camera record of the silhouette loss into `record` (kSilhouetteCameraFloats floats): K row-major 3×3,
// dist = k1 k2 p1 p2 k3, R row-major 3×3, t (mm), the image size and the offset of its distance map in `dt`.
void silhouette_camera_record(const double K[9], const double dist[5], const double R[9], const double t[3],
                              uint32_t width, uint32_t height, uint32_t dt_offset, float* record);
// An empty slot (a frame with fewer views than the batch's): width 0.
void silhouette_empty_record(float* record);
struct SilhouetteLossOp {
  uint32_t frames = 0, n = 0, views = 0;
};

// Sinusoidal positional encoding (kernels_ref/positional_encoding.hpp; docs/model.md, "Positional features"):
// coords holds `tokens` rows of E = `coords` values φ̂ (packed); destination row r (r < rows, row stride
// `stride` floats) receives the features of token r % tokens at columns column … column + 2·L·E − 1:
// feature 2 (l E + i) = sin(2^l π φ̂_i), 2 (l E + i) + 1 = cos(2^l π φ̂_i), l < L = `frequencies`. Forward only.
struct PositionalEncodingOp {
  uint32_t tokens = 0, coords = 0, frequencies = 0, rows = 0, stride = 0, column = 0;
  uint32_t features() const { return 2 * coords * frequencies; }
};

// ARAP local step and right-hand side in the ring form (kernels_ref/arap_local.hpp, arap_rhs.hpp:
// arap_local_ring, arap_rhs_ring) for `frames` frames on one mesh of n vertices, vertex-major: U and rhs are
// n × frames × 3, R is n × frames × 6 (the first two rows of each rotation; the third is their cross product): the
// record of (frame b, vertex k) is number k·frames + b. The mesh data is the ring of kernels_ref/arap_topology.hpp (ArapRingTensors in backend.hpp).
struct ArapOp {
  uint32_t n = 0, frames = 0;
};

// Sparse substitution with k right-hand sides (kernels_ref/arap_subst.hpp) in blocked form: `blocks` blocks
// of packed words (ref::arap_subst_blocks makes them from the row form); b and x are row-major with k columns
// and at least b_rows, x_rows rows. Row and column indices in the packed words are trusted (not checked on
// the device): they must be < b_rows (in) and < x_rows (out, col).
struct ArapSubstOp {
  uint32_t blocks = 0, k = 0, b_rows = 0, x_rows = 0;
};


// ---- GaussianRat's rasteriser (include/ratbody/splat/rasterize.hpp; kernels_ref/splat_*.hpp; docs/kernels.md) ----
// Undistorted pinhole camera: x_c = R X + t (mm, R row-major), u = fx x/z + cx, v = fy y/z + cy, pixel (px, py)
// centred at (px, py); 16×16-pixel tiles, row-major.
inline constexpr uint32_t kSplatTile = 16;
inline constexpr uint32_t kSplatRecordFloats = 12;  // a projected Gaussian and a 2D gradient record (3 vec4s)
// The Jacobian clamp's interval of x/z for an image of `size` pixels along the axis with focal length f and principal
// point c: the image's extent (pixel centres 0 … size − 1, so edges −½ and size − ½) widened by 0.15·size each side,
// seen from the optical axis: lo = −(c + ½ + 0.15·size)/f, hi = (size − ½ − c + 0.15·size)/f. For a centred principal
// point (c = (size − 1)/2) it is 3DGS's ±1.3·size/(2f) = ±1.3·tan(half fov); off centre it is gsplat's lim_x_neg /
// lim_x_pos (in OpenCV's pixel-centre convention). The interval is unchanged by scaling the image (pixel centres kept)
// and by moving the camera, but not by cropping it: a crop keeps its full image's.
struct SplatClampRange {
  double lo = 0, hi = 0;
  bool empty() const { return !(lo < hi); }
};
inline SplatClampRange splat_image_clamp(uint32_t size, double f, double c) {
  const double widen = 0.15 * double(size);
  return {-(c + 0.5 + widen) / f, (double(size) - 0.5 - c + widen) / f};
}
struct SplatCamera {
  uint32_t width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double t[3] = {0, 0, 0};
  double near = 10.0;
  // The Jacobian is taken at x/z clamped to clamp_x (y/z to clamp_y): the limits of the FULL image this camera renders
  // a part of (splat_image_clamp of the uncropped camera), so that a crop (smaller width/height, principal point
  // moved) projects every Gaussian exactly as the full frame does. Empty (the default): this image's own limits.
  SplatClampRange clamp_x, clamp_y;
  SplatClampRange clamp_range_x() const { return clamp_x.empty() ? splat_image_clamp(width, fx, cx) : clamp_x; }
  SplatClampRange clamp_range_y() const { return clamp_y.empty() ? splat_image_clamp(height, fy, cy) : clamp_y; }
  uint32_t tiles_x() const { return (width + kSplatTile - 1) / kSplatTile; }
  uint32_t tiles_y() const { return (height + kSplatTile - 1) / kSplatTile; }
  uint32_t tiles() const { return tiles_x() * tiles_y(); }
};
// Projection of n Gaussians (means 3n, covs 6n upper triangle, opacity n, colour 3n) into records of
// kSplatRecordFloats: mean2d u v, conic a b c (power = −½(a dx² + c dy²) − b dx dy, d = mean2d − pixel), opacity,
// colour r g b, depth z_c, 0, 0; rect 4n words (tile box x0 y0 x1 y1, half-open), key n words (the depth's float
// bits; 0xffffffff when culled), count n words ((x1 − x0)(y1 − y0); 0 when culled).
struct SplatProjectOp {
  uint32_t n = 0;
  SplatCamera camera;
};
// View-dependent colour from degree-1 spherical harmonics (3DGS's convention; kernels_ref/splat_sh.hpp): per
// Gaussian, u the unit direction from the camera centre to the mean (3n), base (3n) the colour's DC part in colour
// units (0.5 + C0·f_dc), sh1 (9n) the degree-1 coefficients channel-major (3DGS's f_rest order):
// colour_c = max(0, base_c − C1 u_y s[3c] + C1 u_z s[3c + 1] − C1 u_x s[3c + 2]). The backward writes ∂L/∂base and
// ∂L/∂sh1 (0 for a clamped channel) and adds the direction's part of ∂L/∂means to d_means.
inline constexpr double kSplatShC0 = 0.28209479177387814;
inline constexpr double kSplatShC1 = 0.4886025119029199;
struct SplatShColourOp {
  uint32_t n = 0;
  double centre[3] = {0, 0, 0};  // the camera centre in world coordinates (mm)
};
// Exclusive scan of n words: out[0] = 0, out[i + 1] = out[i] + in[index ? index[i] : i] (n + 1 outputs).
struct SplatScanOp {
  uint32_t n = 0;
};
// Compaction of n Gaussians' parameter rows (cols floats each) by a scan, for densification and pruning
// (kernels_ref/splat_compact.hpp): flags (2n words, each 0 or 1) say which rows come out — flags[i] (i < n): row i
// survives; flags[n + i]: row i has a child (a clone or a split half) — and offsets (2n + 1 words) is their
// exclusive scan (splat_scan). Entry j with flags[j] = 1 writes out row offsets[j] from row r = j mod n: a survivor
// as it is; a child as its parent plus delta's row r (when delta is given: −0 adds nothing) or, zero_children
// (Adam moments), zeros. So the survivors keep their order and the children follow them in their parents' order;
// rows_out = offsets[2n] rows are written, each exactly once, without atomics.
struct SplatCompactOp {
  uint32_t n = 0, cols = 0, rows_out = 0;
  bool zero_children = false;
};
// Stable sort of n (key, value) word pairs by the key's low `bits` bits (higher bits must be 0 unless bits = 32);
// values, when not given, are 0 … n − 1.
struct SplatSortOp {
  uint32_t n = 0, bits = 32;
};
// Intersections of the n Gaussians in depth order (order n words, offsets n + 1 words, rect 4n words): expanded
// intersection e in [offsets[p], offsets[p + 1]) is Gaussian order[p]'s tile number e − offsets[p] of its box,
// row-major; tile[e] = ty · tiles_x + tx, gaussian[e] = order[p].
struct SplatExpandOp {
  uint32_t n = 0, tiles_x = 0, intersections = 0;
};
// From the sorted tiles (and the sort's values, the expanded index of each sorted intersection): ranges 2 words per
// tile (start, end; 0 0 when empty), sorted_gaussian[s] = gaussian[value[s]], slot_of[value[s]] = s.
struct SplatTileRangesOp {
  uint32_t intersections = 0, tiles = 0;
};
// Front-to-back blending per pixel over its tile's range of the sorted list (records of SplatProjectOp):
// α = min(0.99, o·exp(power)), skipped when power > 0 or α < 1/255; stops before T·(1 − α) < 1e-4;
// image = Σ c α T + T_final · background; final_T; last = 1 + the sorted position of the last blended (0: none).
// max_tile_len bounds the longest tile range (the vk kernel splits the lists into dispatches by it).
struct SplatRasterizeOp {
  uint32_t width = 0, height = 0, intersections = 0, max_tile_len = 0;
  float background[3] = {0, 0, 0};
  uint32_t tiles_x() const { return (width + kSplatTile - 1) / kSplatTile; }
  uint32_t tiles_y() const { return (height + kSplatTile - 1) / kSplatTile; }
};
// Per-Gaussian sum of its intersections' slots (kSplatRecordFloats each, slot s of sorted position s), in expanded
// order: grad[order[p]] = Σ_{e = offsets[p]}^{offsets[p+1]−1} slots[slot_of[e]] (records of kSplatRecordFloats).
struct SplatGatherOp {
  uint32_t n = 0, intersections = 0;
};
// The photometric loss over width·height·3 values (interleaved RGB): sums[0] = Σ|x − y|, sums[1] = Σ SSIM (11×11
// Gaussian window σ 1.5, zero padding, C1 = 0.01², C2 = 0.03²), and d_image = ∂L/∂x of
// L = l1_weight·Σ|x − y|/N + (1 − l1_weight)(1 − Σ SSIM / N), N = 3·width·height.
struct SplatSsimOp {
  uint32_t width = 0, height = 0;
  float l1_weight = 0.8f;
};

}  // namespace ratbody
