// Shape rules shared by both backends.
#include <stdexcept>

#include "ratbody/ops.hpp"

#include "kernels_ref/silhouette_loss.hpp"

namespace ratbody {

GemmOp GemmOp::resolved() const {
  GemmOp r = *this;
  const uint32_t a_rows = trans_a ? K : M, a_cols = trans_a ? M : K;
  const uint32_t b_rows = trans_b ? N : K, b_cols = trans_b ? K : N;
  if (r.lda == 0) r.lda = a_cols;
  if (r.ldb == 0) r.ldb = b_cols;
  if (r.ldc == 0) r.ldc = N;
  if (r.lda < a_cols) throw std::invalid_argument("gemm: lda " + std::to_string(r.lda) + " < " + std::to_string(a_cols));
  if (r.ldb < b_cols) throw std::invalid_argument("gemm: ldb " + std::to_string(r.ldb) + " < " + std::to_string(b_cols));
  if (r.ldc < N) throw std::invalid_argument("gemm: ldc " + std::to_string(r.ldc) + " < N " + std::to_string(N));
  if (r.batch == 0) throw std::invalid_argument("gemm: batch must be at least 1");
  if (r.stride_a == 0) r.stride_a = uint64_t(a_rows) * r.lda;
  if (r.stride_b == 0 && batch > 1) r.stride_b = uint64_t(b_rows) * r.ldb;
  if (r.stride_c == 0) r.stride_c = uint64_t(M) * r.ldc;
  return r;
}

static uint64_t extent(uint32_t batch, uint64_t stride, uint32_t rows, uint32_t ld, uint32_t cols) {
  if (rows == 0 || cols == 0) return 0;
  return uint64_t(batch - 1) * stride + uint64_t(rows - 1) * ld + cols;
}

uint64_t GemmOp::extent_a() const {
  return trans_a ? extent(batch, stride_a, K, lda, M) : extent(batch, stride_a, M, lda, K);
}
uint64_t GemmOp::extent_b() const {
  return trans_b ? extent(batch, stride_b, N, ldb, K) : extent(batch, stride_b, K, ldb, N);
}
uint64_t GemmOp::extent_c() const { return extent(batch, stride_c, M, ldc, N); }

bool is_binary(EwOp op) {
  return op == EwOp::add || op == EwOp::mul || op == EwOp::relu_bwd || op == EwOp::gelu_bwd;
}

std::string to_string(EwOp op) {
  switch (op) {
    case EwOp::add: return "add";
    case EwOp::mul: return "mul";
    case EwOp::scale: return "scale";
    case EwOp::relu: return "relu";
    case EwOp::relu_bwd: return "relu_bwd";
    case EwOp::gelu: return "gelu";
    case EwOp::gelu_bwd: return "gelu_bwd";
  }
  return "?";
}

void silhouette_camera_record(const double K[9], const double dist[5], const double R[9], const double t[3], uint32_t width,
                              uint32_t height, uint32_t dt_offset, float* record) {
  ref::silhouette_camera_record(K, dist, R, t, width, height, dt_offset, record);
}

void silhouette_empty_record(float* record) { ref::silhouette_empty_record(record); }

}  // namespace ratbody
