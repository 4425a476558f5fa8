// The `ref` backend: host memory and the plain references of kernels_ref/.
#include <algorithm>
#include <cstring>

#include "backend/checks.hpp"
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

  void write(Tensor& t, std::span<const float> v) override {
    check_owned(t, "write");
    if (v.size() != t.size()) throw std::invalid_argument("write: size mismatch");
    std::copy(v.begin(), v.end(), span(t).begin());
  }
  void read(const Tensor& t, std::span<float> v) override {
    check_owned(t, "read");
    if (v.size() != t.size()) throw std::invalid_argument("read: size mismatch");
    auto s = span(t);
    std::copy(s.begin(), s.end(), v.begin());
  }
  void fill(Tensor& t, float value) override {
    check_owned(t, "fill");
    auto s = span(t);
    std::fill(s.begin(), s.end(), value);
  }
  void copy(const Tensor& src, Tensor& dst) override {
    check_owned(src, "copy");
    check_owned(dst, "copy");
    if (src.size() != dst.size()) throw std::invalid_argument("copy: size mismatch");
    std::memmove(span(dst).data(), span(src).data(), src.size() * sizeof(float));
  }
  void gemm(const GemmOp& op, const Tensor& a, const Tensor& b, Tensor& c, const Tensor* bias) override {
    check_owned(a, "gemm A");
    check_owned(b, "gemm B");
    check_owned(c, "gemm C");
    if (bias) check_owned(*bias, "gemm bias");
    GemmOp r = op.resolved();
    detail::check_gemm(r, a, b, c, bias);
    ref::gemm(r, span(a), span(b), span(c), bias ? span(*bias) : std::span<float>{});
  }
  void elementwise(EwOp op, const Tensor& a, const Tensor* b, Tensor& y, float alpha) override {
    check_owned(a, "elementwise a");
    check_owned(y, "elementwise y");
    if (b) check_owned(*b, "elementwise b");
    detail::check_elementwise(op, a, b, y);
    ref::elementwise(op, span(a), b ? span(*b) : std::span<float>{}, span(y), alpha);
  }
  void reduce_sum(ReduceAxis axis, uint32_t rows, uint32_t cols, const Tensor& x, Tensor& y) override {
    check_owned(x, "reduce_sum x");
    check_owned(y, "reduce_sum y");
    detail::check_reduce(axis, rows, cols, x, y);
    if (axis == ReduceAxis::rows)
      ref::reduce_rows(rows, cols, span(x), span(y));
    else
      ref::reduce_cols(rows, cols, span(x), span(y));
  }
  void layernorm(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& beta, Tensor& y,
                 Tensor& mean, Tensor& rstd) override {
    for (const Tensor* t : {&x, &gamma, &beta, (const Tensor*)&y, (const Tensor*)&mean, (const Tensor*)&rstd})
      check_owned(*t, "layernorm");
    detail::check_layernorm(op, x, gamma, beta, y, mean, rstd);
    ref::layernorm<float>(op.rows, op.cols, op.eps, span(x), span(gamma), span(beta), span(y), span(mean), span(rstd));
  }
  void layernorm_backward(const LayerNormOp& op, const Tensor& x, const Tensor& gamma, const Tensor& mean,
                          const Tensor& rstd, const Tensor& dy, Tensor& dx, Tensor& dgamma, Tensor& dbeta) override {
    for (const Tensor* t : {&x, &gamma, &mean, &rstd, &dy, (const Tensor*)&dx, (const Tensor*)&dgamma, (const Tensor*)&dbeta})
      check_owned(*t, "layernorm_backward");
    detail::check_layernorm(op, x, gamma, gamma, dy, mean, rstd);
    detail::need(dx, uint64_t(op.rows) * op.cols, "layernorm_backward", "dx");
    detail::need(dgamma, op.cols, "layernorm_backward", "dgamma");
    detail::need(dbeta, op.cols, "layernorm_backward", "dbeta");
    ref::layernorm_backward<float>(op.rows, op.cols, span(x), span(gamma), span(mean), span(rstd), span(dy), span(dx),
                                   span(dgamma), span(dbeta));
  }
  void softmax(const SoftmaxOp& op, const Tensor& x, const Tensor* keep, Tensor& y) override {
    check_owned(x, "softmax");
    check_owned(y, "softmax");
    if (keep) check_owned(*keep, "softmax");
    detail::check_softmax(op, x, keep, y);
    ref::softmax<float>(op.rows, op.cols, op.scale, op.rows_per_mask, span(x), keep ? span(*keep) : std::span<float>{}, span(y));
  }
  void softmax_backward(const SoftmaxOp& op, const Tensor& y, const Tensor& dy, Tensor& dx) override {
    check_owned(y, "softmax_backward");
    check_owned(dy, "softmax_backward");
    check_owned(dx, "softmax_backward");
    detail::check_softmax(op, y, nullptr, dy);
    detail::need(dx, uint64_t(op.rows) * op.cols, "softmax_backward", "dx");
    ref::softmax_backward<float>(op.rows, op.cols, op.scale, span(y), span(dy), span(dx));
  }
  void adamw(const AdamWOp& op, Tensor& param, const Tensor& grad, Tensor& m, Tensor& v) override {
    for (const Tensor* t : {(const Tensor*)&param, &grad, (const Tensor*)&m, (const Tensor*)&v}) check_owned(*t, "adamw");
    detail::check_adamw(op, param, grad, m, v);
    ref::adamw(op, span(param), span(grad), span(m), span(v));
  }

  void point_l2(const PointL2Op& op, const Tensor& pred, const Tensor& target, const Tensor& mask, Tensor& dist,
                Tensor& grad) override {
    for (const Tensor* t : {&pred, &target, &mask, (const Tensor*)&dist, (const Tensor*)&grad}) check_owned(*t, "point_l2");
    detail::check_point_l2(op, pred, target, mask, dist, grad);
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
