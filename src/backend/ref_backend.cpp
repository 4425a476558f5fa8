// The `ref` backend: host memory and the plain references of kernels_ref/.
#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "kernels_ref/adamw.hpp"
#include "kernels_ref/arap_local.hpp"
#include "kernels_ref/arap_rhs.hpp"
#include "kernels_ref/arap_subst.hpp"
#include "kernels_ref/elementwise.hpp"
#include "kernels_ref/layernorm.hpp"
#include "kernels_ref/point_l2.hpp"
#include "kernels_ref/softmax.hpp"
#include "kernels_ref/gemm.hpp"
#include "kernels_ref/reduce.hpp"
#include "ratbody/backend.hpp"

namespace ratbody {
namespace {

struct HostStorage : detail::Storage {
  std::vector<float> data;
};

class RefBackend final : public Backend {
 public:
  std::string name() const override { return "ref"; }

  void run_write(Tensor& t, std::span<const float> v) override {
    std::copy(v.begin(), v.end(), span(t).begin());
  }
  void run_read(const Tensor& t, std::span<float> v) override {
    auto s = span(t);
    std::copy(s.begin(), s.end(), v.begin());
  }
  void run_fill(Tensor& t, float value) override {
    auto s = span(t);
    std::fill(s.begin(), s.end(), value);
  }
  void run_copy(const Tensor& src, Tensor& dst) override {
    std::memmove(span(dst).data(), span(src).data(), src.size() * sizeof(float));
  }
  void run_gemm(const GemmOp& op, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias) override {
    ref::gemm(op, span(a), span(b), span(c), bias ? span(*bias) : std::span<float>{});
  }
  void run_elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha) override {
    ref::elementwise(op, span(a), b ? span(*b) : std::span<float>{}, span(y), alpha);
  }
  void run_reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) override {
    if (axis == ReduceAxis::rows)
      ref::reduce_rows(rows, cols, span(x), span(y));
    else
      ref::reduce_cols(rows, cols, span(x), span(y));
  }
  void run_layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta, Tensor& y,
                 Tensor& mean, Tensor& rstd) override {
    ref::layernorm<float>(op.rows, op.cols, op.eps, span(x), span(gamma), span(beta), span(y), span(mean), span(rstd));
  }
  void run_layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& mean,
                          const Tensor& rstd, const Tensor& dy, Tensor& dx, Tensor& dgamma, Tensor& dbeta) override {
    ref::layernorm_backward<float>(op.rows, op.cols, span(x), span(gamma), span(mean), span(rstd), span(dy), span(dx),
                                   span(dgamma), span(dbeta));
  }
  void run_softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y) override {
    ref::softmax<float>(op.rows, op.cols, op.scale, op.rows_per_mask, span(x), keep ? span(*keep) : std::span<float>{}, span(y));
  }
  void run_softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx) override {
    ref::softmax_backward<float>(op.rows, op.cols, op.scale, span(y), span(dy), span(dx));
  }
  void run_adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v) override {
    ref::adamw(op, span(param), span(grad), span(m), span(v));
  }

  void run_point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask, Tensor& dist,
                Tensor& grad) override {
    ref::point_l2<float>(op.n, op.scale, span(pred), span(target), span(mask), span(dist), span(grad));
  }

  void run_arap_local(const ArapOp& op, const ArapRingTensors& ring, const Tensor& U, Tensor& R) override {
    const std::vector<uint32_t> offset = ring_offsets(op, ring, ring.local, "arap_local");
    ref::arap_local_ring(int(op.n), int(op.frames), offset.data(), span(ring.local).data(), span(U).data(),
                         span(R).data(), {1, op.frames});
  }
  void run_arap_rhs(const ArapOp& op, const ArapRingTensors& ring, const Tensor& R, Tensor& rhs) override {
    const std::vector<uint32_t> offset = ring_offsets(op, ring, ring.rhs, "arap_rhs");
    ref::arap_rhs_ring(int(op.n), int(op.frames), offset.data(), span(ring.rhs).data(), span(R).data(),
                       span(rhs).data(), {1, op.frames});
  }
  void run_arap_subst(const ArapSubstOp& op, const Tensor& rows, const Tensor& entries, const Tensor& b,
                      Tensor& x) override {
    const std::vector<uint32_t> bw = words(rows), ew = words(entries);
    // Indices are checked here (the device trusts them; ArapSubstOp): a bad one would read out of bounds.
    const size_t count = ew.size() / ref::kSubstEntryWords;
    uint32_t prev = 0;
    for (uint32_t q = 0; q < op.blocks; ++q) {
      const uint32_t* w = bw.data() + size_t(ref::kSubstBlockWords) * q;
      bool ok = w[0] >= prev && w[0] <= count && w[1] >= 1 && w[1] <= ref::kSubstBlock;
      for (uint32_t i = 0; ok && i < w[1]; ++i) ok = w[4 + i] < op.b_rows && w[8 + i] < op.x_rows;
      if (!ok) throw std::invalid_argument("arap_subst: block " + std::to_string(q) + " has an index out of range");
      prev = w[0];
    }
    if (prev != count) throw std::invalid_argument("arap_subst: the last block must end at the last entry");
    for (size_t e = 0; e < count; ++e)
      if (ew[ref::kSubstEntryWords * e + 4] >= op.x_rows) throw std::invalid_argument("arap_subst: an entry's column is out of range");
    ref::arap_subst(op.blocks, op.k, bw.data(), ew.data(), span(b).data(), span(x).data());
  }

  void finish() override {}

 protected:
  std::shared_ptr<detail::Storage> allocate(size_t n) override {
    auto s = std::make_shared<HostStorage>();
    s->data.resize(n);
    return s;
  }

 private:
  // 32-bit words stored by their bits in a float tensor, copied out (no aliasing of float storage as int).
  static std::vector<uint32_t> words(const Tensor& t) {
    std::vector<uint32_t> w(t.size());
    std::memcpy(w.data(), span(t).data(), t.size() * sizeof(float));
    return w;
  }

  // The ring offsets, checked against the table (entries in range, vertices < n): the device trusts them.
  static std::vector<uint32_t> ring_offsets(const ArapOp& op, const ArapRingTensors& ring, const Tensor& table,
                                            const char* name) {
    std::vector<uint32_t> offset = words(ring.offset);
    const std::vector<uint32_t> t = words(table);
    for (uint32_t k = 0; k < op.n; ++k)
      if (offset[k] > offset[k + 1] || offset[k + 1] > t.size() / 4)
        throw std::invalid_argument(std::string(name) + ": ring offsets out of order or past the table");
    for (uint32_t e = offset[0]; e < offset[op.n]; ++e)
      if (t[4 * e + 3] >= op.n) throw std::invalid_argument(std::string(name) + ": ring entry names a vertex >= n");
    return offset;
  }

  static std::span<float> span(const Tensor& t) {
    auto* s = static_cast<HostStorage*>(t.storage());
    return std::span<float>(s->data.data() + t.offset(), t.size());
  }
};

}  // namespace

std::unique_ptr<Backend> make_ref_backend() { return std::make_unique<RefBackend>(); }

}  // namespace ratbody
