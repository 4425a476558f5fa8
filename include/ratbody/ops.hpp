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

}  // namespace ratbody
