// AdamW over a set of parameters (the kernel: shaders/adamw.comp; formulas: ratbody::AdamWOp).
#pragma once
#include <vector>

#include "ratbody/nn/network.hpp"

namespace ratbody::nn {

class AdamW {
 public:
  AdamW(Backend& be, const std::vector<Parameter>& params, AdamWOp hyper);
  // One step with the gradients currently in the parameters' grad tensors, at learning rate `lr`.
  void step(Backend& be, float lr);
  uint32_t steps() const { return step_; }

  // The optimiser's state, for checkpoints that resume training exactly: the moment estimates (one pair per
  // parameter, in the order given) and the step count.
  const std::vector<Tensor>& first_moments() const { return m_; }
  const std::vector<Tensor>& second_moments() const { return v_; }
  void restore(Backend& be, const std::vector<std::vector<float>>& m, const std::vector<std::vector<float>>& v,
               uint32_t steps);

 private:
  std::vector<Parameter> params_;
  std::vector<Tensor> m_, v_;
  AdamWOp hyper_;
  uint32_t step_ = 0;
};

}  // namespace ratbody::nn
