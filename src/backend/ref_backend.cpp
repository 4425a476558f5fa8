// The `ref` backend: host memory and the plain references of kernels_ref/.
#include <algorithm>
#include <cstring>

#include "kernels_ref/adamw.hpp"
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

  void finish() override {}

 protected:
  std::shared_ptr<detail::Storage> allocate(size_t n) override {
    auto s = std::make_shared<HostStorage>();
    s->data.resize(n);
    return s;
  }

 private:
  static std::span<float> span(const Tensor& t) {
    auto* s = static_cast<HostStorage*>(t.storage());
    return std::span<float>(s->data.data() + t.offset(), t.size());
  }
};

}  // namespace

std::unique_ptr<Backend> make_ref_backend() { return std::make_unique<RefBackend>(); }

}  // namespace ratbody
