#include "ratbody/nn/adamw.hpp"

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

}  // namespace ratbody::nn
