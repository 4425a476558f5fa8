#include "kernels_ref/gemm.hpp"

#include <vector>

namespace ratbody::ref {

void gemm(const GemmOp& op, std::span<const float> a, std::span<const float> b, std::span<float> c,
          std::span<const float> bias) {
  std::vector<double> row(op.N);
  for (uint32_t s = 0; s < op.batch; ++s) {
    const float* A = a.data() + s * op.stride_a;
    const float* B = b.data() + s * op.stride_b;
    float* C = c.data() + s * op.stride_c;
    for (uint32_t m = 0; m < op.M; ++m) {
      std::fill(row.begin(), row.end(), 0.0);
      for (uint32_t k = 0; k < op.K; ++k) {
        double av = op.trans_a ? A[size_t(k) * op.lda + m] : A[size_t(m) * op.lda + k];
        for (uint32_t n = 0; n < op.N; ++n)
          row[n] += av * (op.trans_b ? B[size_t(n) * op.ldb + k] : B[size_t(k) * op.ldb + n]);
      }
      float* Cm = C + size_t(m) * op.ldc;
      for (uint32_t n = 0; n < op.N; ++n) {
        double v = op.alpha * row[n];
        if (op.beta != 0.0f) v += double(op.beta) * Cm[n];  // beta == 0: C is not read (it may hold NaN)
        if (!bias.empty()) v += bias[n];
        Cm[n] = static_cast<float>(v);
      }
    }
  }
}

}  // namespace ratbody::ref
