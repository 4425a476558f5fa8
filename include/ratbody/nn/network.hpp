// The RatBodyFormer network core: keypoint tokens in, per-surface-point displacements out.
//
//   encoder tokens   e0 = E_p [f_p]          f_p: per keypoint, its normalised displacement (3) and its
//                                            positional features (P), concatenated (built by the caller)
//   decoder queries  q0 = E_b [f_b]          f_b: per surface point, likewise
//   memory           m  = LN_e(Enc_L(... Enc_1(e0)))     pre-norm encoder layers, missing keypoints masked
//   output           y  = LN_d(Dec_L(... Dec_1(q0, m))) then  delta = H y   (H: d -> 3)
//
// E_p, E_b and H are Linear layers. All tensors are row-major batch x tokens x features.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "ratbody/nn/transformer.hpp"

namespace ratbody::nn {

struct NetworkConfig {
  uint32_t d = 128, heads = 8, hidden = 512, encoder_layers = 3, decoder_layers = 3;
  uint32_t token_features = 3 + 64;  // 3 displacement components + positional features
  uint64_t seed = 1;
};

// A named parameter with its gradient (for optimisers and checkpoints).
struct Parameter {
  std::string name;
  Tensor* value;
  Tensor* grad;
};

class Network {
 public:
  struct Shape {
    uint32_t batch = 0, keypoints = 0, points = 0;
  };
  struct Cache {
    Tensor e0, q0, memory_pre, memory, y_pre, y;
    std::vector<Tensor> enc_in, dec_in;  // the input of each layer
    std::vector<EncoderLayer::Cache> enc;
    std::vector<DecoderLayer::Cache> dec;
    LayerNorm::Cache ln_e, ln_d;
  };

  Network(Backend& be, const NetworkConfig& config);
  const NetworkConfig& config() const { return config_; }

  // f_p: batch x K x F, f_b: batch x N x F, keep: batch x K flags or null; delta: batch x N x 3.
  void forward(Backend& be, const Shape& s, const Tensor& f_p, const Tensor& f_b, const Tensor* keep, Tensor& delta,
               Cache& cache);
  // Writes every parameter's gradient for the loss whose gradient with respect to delta is ddelta, and, where
  // given, the gradients with respect to the inputs: df_p (batch x K x F) and df_b (batch x N x F), written (not
  // added to). They are the first Linear layers' input gradients (dy W, one GEMM each: deterministic, no
  // atomics). A keypoint that keep masks gets an exact zero row (it reaches delta only as a masked key).
  void backward(Backend& be, const Shape& s, const Tensor& f_p, const Tensor& f_b, const Tensor* keep,
                const Cache& cache, const Tensor& ddelta, Tensor* df_p = nullptr, Tensor* df_b = nullptr);

  std::vector<Parameter> parameters();

 private:
  NetworkConfig config_;
  Linear embed_p_, embed_b_, head_;
  std::vector<EncoderLayer> encoder_;
  std::vector<DecoderLayer> decoder_;
  LayerNorm ln_e_, ln_d_;
};

}  // namespace ratbody::nn
