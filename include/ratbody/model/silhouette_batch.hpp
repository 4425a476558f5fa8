// L_s for many frames on a backend (the kernels silhouette_loss + silhouette_loss_reduce, Backend::silhouette_loss):
// built once per fit from every frame's views, which uploads their distance transforms once; then each
// evaluate() uploads the points, runs the kernels and reads back one loss and one gradient per frame, equal to
// float precision to model::silhouette_loss frame by frame (tests/test_silhouette_loss_kernel.cpp).
//
//   model::SilhouetteBatch batch(backend, views);          // views[f]: the SilhouetteViews of frame f
//   auto r = batch.evaluate(points_world);                 // points_world[f]: N × 3, mm
//   // r.loss[f] == silhouette_loss(views[f], points_world[f], &g) and r.grad[f] == g, to float precision
//
// The distance transforms go to the device in chunks of whole frames of at most max_chunk_floats floats each
// (default 24 Mi floats, 96 MiB: under lavapipe's 128 MiB per storage binding); one op call per chunk. Frames
// may have different numbers of views (the missing ones are empty camera slots).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "ratbody/backend.hpp"
#include "ratbody/model/silhouette_loss.hpp"

namespace ratbody::model {

struct SilhouetteBatchResult {
  std::vector<double> loss;            // per frame: the mean over its (point, view) pairs in front (0 when none)
  std::vector<long> pairs;             // per frame: how many (point, view) pairs were in front
  std::vector<Eigen::MatrixXd> grad;   // per frame: ∂loss/∂X (N × 3)
};

class SilhouetteBatch {
 public:
  static constexpr size_t kDefaultChunkFloats = size_t(24) << 20;

  SilhouetteBatch(Backend& backend, const std::vector<std::vector<SilhouetteView>>& frames,
                  size_t max_chunk_floats = kDefaultChunkFloats);
  // The same from pointers (one per frame; none may be null).
  SilhouetteBatch(Backend& backend, const std::vector<const std::vector<SilhouetteView>*>& frames,
                  size_t max_chunk_floats = kDefaultChunkFloats);

  int frames() const { return frames_; }
  int chunks() const { return static_cast<int>(chunks_.size()); }
  // points_world: one N × 3 matrix per frame (the same N for all). InputError on a wrong count or shape.
  SilhouetteBatchResult evaluate(const std::vector<Eigen::MatrixXd>& points_world);
  // Frames first … first + points_world.size() − 1 only (the same values as in a full evaluate): for callers
  // that produce the points a few frames at a time.
  SilhouetteBatchResult evaluate(const std::vector<Eigen::MatrixXd>& points_world, int first);

 private:
  struct Chunk {
    int frame0 = 0, frames = 0;
    Tensor cameras, dt;
  };
  void build(const std::vector<const std::vector<SilhouetteView>*>& frames, size_t max_chunk_floats);

  Backend& be_;
  int frames_ = 0;
  uint32_t views_ = 0;  // camera slots per frame (the most views of any frame)
  std::vector<Chunk> chunks_;
  Tensor x_, loss_, grad_;  // reused while N stays
  int n_ = -1;
};

}  // namespace ratbody::model
