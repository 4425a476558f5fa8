// nn::Linear and nn::MultiHeadAttention: vk against ref (outputs and every gradient), and the gradients
// against central differences of the forward along random directions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "ratbody/nn/attention.hpp"
#include "support/kernel_harness.hpp"

using namespace ratbody;
using nn::AttentionShape;
using nn::MultiHeadAttention;

namespace {

const AttentionShape kShape{3, 7, 5};  // 3 frames, 7 query tokens, 5 key tokens
constexpr uint32_t kD = 16, kHeads = 4;

std::vector<float> keep_mask() {
  std::vector<float> keep(kShape.batch * kShape.lk, 1.0f);
  keep[1] = 0.0f;                    // frame 0 misses key 1
  keep[kShape.lk + 4] = 0.0f;        // frame 1 misses key 4
  return keep;
}

struct Outputs {
  std::vector<float> y, dxq, dxkv, gq, gk, gv, go, gbo;
};

Outputs run(Backend& be, uint64_t seed, bool masked, uint64_t chunk_bytes = MultiHeadAttention::kChunkBytes) {
  auto a = MultiHeadAttention::create(be, kD, kHeads, seed);
  a.chunk_bytes = chunk_bytes;
  const size_t nq = size_t(kShape.batch) * kShape.lq * kD, nk = size_t(kShape.batch) * kShape.lk * kD;
  Tensor xq = be.tensor(random_vector(nq, seed + 100)), xkv = be.tensor(random_vector(nk, seed + 101));
  Tensor keep = be.tensor(keep_mask()), y = be.tensor(nq), dy = be.tensor(random_vector(nq, seed + 102));
  Tensor dxq = be.tensor(nq), dxkv = be.tensor(nk);
  be.fill(dxq, std::nanf(""));
  be.fill(dxkv, std::nanf(""));
  MultiHeadAttention::Cache cache;
  a.forward(be, kShape, xq, xkv, masked ? &keep : nullptr, y, cache);
  a.backward(be, kShape, xq, xkv, masked ? &keep : nullptr, cache, dy, dxq, dxkv);
  return {be.read(y), be.read(dxq), be.read(dxkv), be.read(a.q.grad_weight), be.read(a.k.grad_weight),
          be.read(a.v.grad_weight), be.read(a.o.grad_weight), be.read(a.o.grad_bias)};
}

std::vector<std::vector<float>> all(const Outputs& o) { return {o.y, o.dxq, o.dxkv, o.gq, o.gk, o.gv, o.go, o.gbo}; }

}  // namespace

TEST(nn_attention, frames_per_chunk_keeps_one_heads_scores_near_the_budget) {
  MultiHeadAttention a;
  EXPECT_EQ(a.frames_per_chunk({64, 157, 157}), 2u);   // 98.6 KB per frame and head, 256 KiB budget
  EXPECT_EQ(a.frames_per_chunk({64, 157, 10}), 41u);   // cross-attention to 10 keypoints
  EXPECT_EQ(a.frames_per_chunk({64, 10, 10}), 64u);    // the encoder: all frames at once
  EXPECT_EQ(a.frames_per_chunk({3, 600, 600}), 1u);    // at least one frame
  a.chunk_bytes = 1;
  EXPECT_EQ(a.frames_per_chunk(kShape), 1u);
}

TEST(nn_attention, chunks_of_frames_give_the_same_bytes_as_one_chunk) {
  // One frame per chunk (3 chunks) against all frames in one: the same bytes on ref (no sum runs across
  // frames); on vk the same within the vk-against-ref bound, and vk chunked against ref.
  for (bool masked : {false, true}) {
    auto ref = ratbody::test::ref_backend();
    auto vk = ratbody::test::vk_backend();
    const auto one = all(run(*ref, 7, masked, uint64_t(1) << 40)), chunked = all(run(*ref, 7, masked, 1));
    const auto vk_one = all(run(*vk, 7, masked, uint64_t(1) << 40)), vk_chunked = all(run(*vk, 7, masked, 1));
    for (size_t k = 0; k < one.size(); ++k) {
      ASSERT_EQ(one[k].size(), chunked[k].size());
      EXPECT_EQ(0, std::memcmp(one[k].data(), chunked[k].data(), one[k].size() * 4)) << "ref output " << k << (masked ? " (masked)" : "");
      for (float v : vk_chunked[k]) ASSERT_FALSE(std::isnan(v)) << "vk output " << k << " not written";
      EXPECT_LE(normalised_error(vk_chunked[k], one[k]), k == 0 ? 1e-10 : 1e-9) << "vk chunked vs ref, output " << k;
      EXPECT_LE(normalised_error(vk_chunked[k], vk_one[k]), k == 0 ? 1e-10 : 1e-9) << "vk chunked vs one chunk, output " << k;
    }
  }
}

TEST(nn_attention, vk_matches_ref_forward_and_backward) {
  for (bool masked : {false, true}) {
    auto vk = ratbody::test::vk_backend();
    auto ref = ratbody::test::ref_backend();
    Outputs a = run(*vk, 7, masked), b = run(*ref, 7, masked);
    const char* m = masked ? " (masked)" : "";
    EXPECT_LE(normalised_error(a.y, b.y), 1e-10) << "y" << m;
    EXPECT_LE(normalised_error(a.dxq, b.dxq), 1e-9) << "dxq" << m;
    EXPECT_LE(normalised_error(a.dxkv, b.dxkv), 1e-9) << "dxkv" << m;
    EXPECT_LE(normalised_error(a.gq, b.gq), 1e-9) << "dWq" << m;
    EXPECT_LE(normalised_error(a.gk, b.gk), 1e-9) << "dWk" << m;
    EXPECT_LE(normalised_error(a.gv, b.gv), 1e-9) << "dWv" << m;
    EXPECT_LE(normalised_error(a.go, b.go), 1e-9) << "dWo" << m;
    EXPECT_LE(normalised_error(a.gbo, b.gbo), 1e-9) << "dbo" << m;
  }
}

TEST(nn_attention, masked_keys_get_no_gradient_and_no_weight) {
  auto be = ratbody::test::ref_backend();
  Outputs r = run(*be, 3, true);
  // Key 1 of frame 0 is missing: its input row receives no gradient through K or V.
  for (uint32_t c = 0; c < kD; ++c) EXPECT_EQ(r.dxkv[1 * kD + c], 0.0f);
  for (float v : r.dxkv) ASSERT_FALSE(std::isnan(v));
}

TEST(nn_attention, gradients_match_central_differences) {
  // L = sum dy * y. Directional derivatives along random u for x_q, x_kv and Wq, against
  // (L(p + h u) - L(p - h u)) / 2h on the ref backend (float storage, double accumulation).
  auto be = ratbody::test::ref_backend();
  const uint64_t seed = 11;
  auto a = MultiHeadAttention::create(*be, kD, kHeads, seed);
  const size_t nq = size_t(kShape.batch) * kShape.lq * kD, nk = size_t(kShape.batch) * kShape.lk * kD;
  auto xq = random_vector(nq, seed + 100), xkv = random_vector(nk, seed + 101), w = random_vector(nq, seed + 102);
  auto wq = be->read(a.q.weight);
  auto uq = random_vector(nq, 1), ukv = random_vector(nk, 2), uw = random_vector(wq.size(), 3);
  Tensor keep = be->tensor(keep_mask());
  auto loss = [&](double h) {
    std::vector<float> xq2(nq), xkv2(nk), wq2(wq.size());
    for (size_t i = 0; i < nq; ++i) xq2[i] = float(xq[i] + h * uq[i]);
    for (size_t i = 0; i < nk; ++i) xkv2[i] = float(xkv[i] + h * ukv[i]);
    for (size_t i = 0; i < wq.size(); ++i) wq2[i] = float(wq[i] + h * uw[i]);
    be->write(a.q.weight, wq2);
    Tensor tq = be->tensor(xq2), tkv = be->tensor(xkv2), y = be->tensor(nq);
    MultiHeadAttention::Cache c;
    a.forward(*be, kShape, tq, tkv, &keep, y, c);
    auto yv = be->read(y);
    double l = 0;
    for (size_t i = 0; i < nq; ++i) l += double(w[i]) * yv[i];
    return l;
  };
  const double h = 1e-2;
  const double fd = (loss(h) - loss(-h)) / (2 * h);
  be->write(a.q.weight, wq);
  Tensor tq = be->tensor(xq), tkv = be->tensor(xkv), y = be->tensor(nq), dy = be->tensor(w);
  Tensor dxq = be->tensor(nq), dxkv = be->tensor(nk);
  MultiHeadAttention::Cache c;
  a.forward(*be, kShape, tq, tkv, &keep, y, c);
  a.backward(*be, kShape, tq, tkv, &keep, c, dy, dxq, dxkv);
  auto gq = be->read(dxq), gkv = be->read(dxkv), gw = be->read(a.q.grad_weight);
  double analytic = 0;
  for (size_t i = 0; i < nq; ++i) analytic += double(gq[i]) * uq[i];
  for (size_t i = 0; i < nk; ++i) analytic += double(gkv[i]) * ukv[i];
  for (size_t i = 0; i < gw.size(); ++i) analytic += double(gw[i]) * uw[i];
  EXPECT_NEAR(analytic, fd, 2e-3 * std::max(1.0, std::abs(fd))) << "analytic " << analytic << " fd " << fd;
}

TEST(nn_attention, width_not_divisible_by_heads_is_a_clear_error) {
  auto be = ratbody::test::ref_backend();
  EXPECT_THROW(MultiHeadAttention::create(*be, 10, 4, 1), std::invalid_argument);
}
