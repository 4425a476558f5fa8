#include "kernels_ref/silhouette_loss.hpp"

namespace ratbody::ref {

void silhouette_camera_record(const double K[9], const double dist[5], const double R[9], const double t[3],
                              uint32_t width, uint32_t height, uint32_t dt_offset, float* r) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r[4 * i + j] = float(R[3 * i + j]);
    r[4 * i + 3] = float(t[i]);
  }
  r[12] = float(K[0]), r[13] = float(K[1]), r[14] = float(K[2]), r[15] = float(K[5]);
  r[16] = float(K[4]), r[17] = float(dist[0]), r[18] = float(dist[1]), r[19] = float(dist[4]);
  r[20] = float(dist[2]), r[21] = float(dist[3]);
  std::memcpy(r + 22, &width, 4);
  std::memcpy(r + 23, &height, 4);
  std::memcpy(r + 24, &dt_offset, 4);
  r[25] = r[26] = r[27] = 0.0f;
}

void silhouette_empty_record(float* r) {
  for (uint32_t i = 0; i < kSilhouetteCameraFloats; ++i) r[i] = 0.0f;  // width 0 (all-zero bits)
}

}  // namespace ratbody::ref
