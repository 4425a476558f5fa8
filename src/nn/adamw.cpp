#include "ratbody/nn/adamw.hpp"

#include <stdexcept>

namespace ratbody::nn {

AdamW::AdamW(Backend& be, const std::vector<Parameter>& params, AdamWOp hyper) : params_(params), hyper_(hyper) {
  for (const auto& p : params_) {
    m_.push_back(be.tensor(p.value->size()));
    v_.push_back(be.tensor(p.value->size()));
    be.fill(m_.back(), 0.0f);
    be.fill(v_.back(), 0.0f);
  }
}

void AdamW::step(Backend& be, float lr) {
  AdamWOp op = hyper_;
  op.lr = lr;
  op.step = ++step_;
  for (size_t i = 0; i < params_.size(); ++i) be.adamw(op, *params_[i].value, *params_[i].grad, m_[i], v_[i]);
}

void AdamW::restore(Backend& be, const std::vector<std::vector<float>>& m, const std::vector<std::vector<float>>& v,
                    uint32_t steps) {
  if (m.size() != m_.size() || v.size() != v_.size()) throw std::invalid_argument("adamw: restore with the wrong parameter count");
  for (size_t i = 0; i < m_.size(); ++i) {
    be.write(m_[i], m[i]);
    be.write(v_[i], v[i]);
  }
  step_ = steps;
}

}  // namespace ratbody::nn
