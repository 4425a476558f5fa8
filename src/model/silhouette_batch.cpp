#include "ratbody/model/silhouette_batch.hpp"

#include <algorithm>
#include <string>

#include "ratbody/error.hpp"

namespace ratbody::model {
namespace {
std::vector<const std::vector<SilhouetteView>*> pointers(const std::vector<std::vector<SilhouetteView>>& frames) {
  std::vector<const std::vector<SilhouetteView>*> p;
  for (const auto& f : frames) p.push_back(&f);
  return p;
}
}  // namespace

SilhouetteBatch::SilhouetteBatch(Backend& backend, const std::vector<std::vector<SilhouetteView>>& frames,
                                 size_t max_chunk_floats)
    : be_(backend) {
  build(pointers(frames), max_chunk_floats);
}

SilhouetteBatch::SilhouetteBatch(Backend& backend, const std::vector<const std::vector<SilhouetteView>*>& frames,
                                 size_t max_chunk_floats)
    : be_(backend) {
  build(frames, max_chunk_floats);
}

void SilhouetteBatch::build(const std::vector<const std::vector<SilhouetteView>*>& frames, size_t max_chunk_floats) {
  frames_ = static_cast<int>(frames.size());
  std::vector<size_t> floats(frames.size(), 0);
  for (size_t f = 0; f < frames.size(); ++f) {
    if (!frames[f]) throw InputError("silhouette batch: frame " + std::to_string(f) + " has no view list");
    views_ = std::max<uint32_t>(views_, uint32_t(frames[f]->size()));
    for (size_t v = 0; v < frames[f]->size(); ++v) {
      const SilhouetteView& view = (*frames[f])[v];
      const PinholeCamera& c = view.camera;
      if (c.width < 2 || c.height < 2 || view.distance.size() != size_t(c.width) * c.height)
        throw InputError("silhouette batch: frame " + std::to_string(f) + " view " + std::to_string(v) + ": a " +
                         std::to_string(c.width) + "x" + std::to_string(c.height) + " camera with a distance transform of " +
                         std::to_string(view.distance.size()) + " pixels (needs width x height, at least 2x2)");
      floats[f] += view.distance.size();
    }
    if (floats[f] > max_chunk_floats)
      throw InputError("silhouette batch: frame " + std::to_string(f) + "'s distance transforms (" + std::to_string(floats[f]) +
                       " floats) exceed one chunk (" + std::to_string(max_chunk_floats) + ")");
  }
  if (views_ == 0) views_ = 1;  // frames without views: empty slots, loss 0
  // Chunks of whole consecutive frames.
  for (int f0 = 0; f0 < frames_;) {
    int f1 = f0;
    size_t total = 0;
    while (f1 < frames_ && total + floats[f1] <= max_chunk_floats) total += floats[f1++];
    Chunk ch;
    ch.frame0 = f0, ch.frames = f1 - f0;
    std::vector<float> records(size_t(ch.frames) * views_ * kSilhouetteCameraFloats), dt;
    dt.reserve(std::max<size_t>(total, 4));
    for (int f = f0; f < f1; ++f)
      for (uint32_t v = 0; v < views_; ++v) {
        float* r = &records[(size_t(f - f0) * views_ + v) * kSilhouetteCameraFloats];
        if (v >= frames[f]->size()) {
          silhouette_empty_record(r);
          continue;
        }
        const SilhouetteView& view = (*frames[f])[v];
        const PinholeCamera& c = view.camera;
        double K[9], d[5] = {c.k1, c.k2, c.p1, c.p2, c.k3}, R[9], t[3];
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) K[3 * i + j] = c.K(i, j), R[3 * i + j] = c.R(i, j);
          t[i] = c.t(i);
        }
        silhouette_camera_record(K, d, R, t, uint32_t(c.width), uint32_t(c.height), uint32_t(dt.size()), r);
        dt.insert(dt.end(), view.distance.begin(), view.distance.end());
      }
    if (dt.size() < 4) dt.resize(4, 0.0f);  // the op wants at least one 2 x 2 image's worth
    ch.cameras = be_.tensor(records);
    ch.dt = be_.tensor(dt);
    chunks_.push_back(std::move(ch));
    f0 = f1;
  }
}

SilhouetteBatchResult SilhouetteBatch::evaluate(const std::vector<Eigen::MatrixXd>& points) {
  if (static_cast<int>(points.size()) != frames_)
    throw InputError("silhouette batch: " + std::to_string(points.size()) + " point sets for " + std::to_string(frames_) +
                     " frames");
  return evaluate(points, 0);
}

SilhouetteBatchResult SilhouetteBatch::evaluate(const std::vector<Eigen::MatrixXd>& points, int first) {
  const int count = static_cast<int>(points.size());
  if (first < 0 || first + count > frames_)
    throw InputError("silhouette batch: frames " + std::to_string(first) + " .. " + std::to_string(first + count - 1) +
                     " asked of " + std::to_string(frames_));
  SilhouetteBatchResult r;
  if (count == 0) return r;
  const int N = static_cast<int>(points[0].rows());
  for (size_t f = 0; f < points.size(); ++f)
    if (points[f].rows() != N || points[f].cols() != 3)
      throw InputError("silhouette batch: frame " + std::to_string(first + f) + "'s points are " +
                       std::to_string(points[f].rows()) + "x" + std::to_string(points[f].cols()) + ", expected " +
                       std::to_string(N) + "x3");
  r.loss.assign(count, 0.0);
  r.pairs.assign(count, 0);
  r.grad.assign(count, Eigen::MatrixXd::Zero(N, 3));
  if (N == 0) return r;
  const size_t per = size_t(N) * 3;
  if (N != n_) {
    x_ = be_.tensor(per * frames_);
    grad_ = be_.tensor(per * frames_);
    loss_ = be_.tensor(size_t(2) * frames_);
    n_ = N;
  }
  std::vector<float> x(per * count);
  for (int f = 0; f < count; ++f)
    for (int j = 0; j < N; ++j)
      for (int a = 0; a < 3; ++a) x[f * per + 3 * j + a] = float(points[f](j, a));
  Tensor xw = x_.slice(first * per, count * per);
  be_.write(xw, x);
  // One op per chunk that holds some of the frames asked for.
  for (const Chunk& ch : chunks_) {
    const int a = std::max(first, ch.frame0), b = std::min(first + count, ch.frame0 + ch.frames);
    if (a >= b) continue;
    const size_t rec = size_t(views_) * kSilhouetteCameraFloats;
    const Tensor cams = ch.cameras.slice((a - ch.frame0) * rec, (b - a) * rec), xs = x_.slice(a * per, (b - a) * per);
    Tensor gs = grad_.slice(a * per, (b - a) * per), ls = loss_.slice(size_t(2) * a, size_t(2) * (b - a));
    be_.silhouette_loss({uint32_t(b - a), uint32_t(N), views_}, cams, ch.dt, xs, ls, gs);
  }
  const std::vector<float> loss = be_.read(loss_.slice(size_t(2) * first, size_t(2) * count)),
                           grad = be_.read(grad_.slice(first * per, count * per));
  for (int f = 0; f < count; ++f) {
    const double pairs = loss[2 * f + 1];
    r.pairs[f] = static_cast<long>(pairs);
    r.loss[f] = pairs > 0 ? double(loss[2 * f]) / pairs : 0.0;
    for (int j = 0; j < N; ++j)
      for (int a = 0; a < 3; ++a) r.grad[f](j, a) = grad[f * per + 3 * j + a];
  }
  return r;
}

}  // namespace ratbody::model
