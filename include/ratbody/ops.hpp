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

}  // namespace ratbody
