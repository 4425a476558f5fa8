// GaussianRat's cameras and images: the rasteriser's PinholeCamera from a calibrated camera (Anipose's
// calibration.toml, as a dataset carries it), the training images undistorted once (OpenCV) so that the pinhole
// with the undistorted intrinsics explains them, optionally at a lower resolution; strict image reading.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "ratbody/data/calibration.hpp"
#include "ratbody/splat/rasterize.hpp"

namespace ratbody::splat {

// An RGB image, float in [0, 1], row-major height·width·3 (the rasteriser's image layout).
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgb;
};

// A calibrated camera ready for the rasteriser: the pinhole of the undistorted image and what undistorts the
// camera's own images into it. Built once per camera; undistort() is then a table look-up per pixel.
class CameraView {
 public:
  struct Options {
    // Resolution of the undistorted images as a fraction of the calibrated one (0 < scale ≤ 1): the intrinsics
    // are scaled with pixel centres kept (u' = (u + ½)·scale − ½), the images area-averaged.
    double scale = 1.0;
    // cv::getOptimalNewCameraMatrix's alpha: 0 keeps only valid pixels (no black border), 1 keeps every source
    // pixel. Used only when the camera has distortion; without any, the intrinsics are kept exactly.
    double alpha = 0.0;
    double near = 10.0;  // mm, the pinhole's near plane
  };
  // InputError naming `source` and the camera when the calibration is unusable (size, focal length, matrix).
  CameraView(const data::CameraCalibration& calibration, const Options& options, const std::string& source);
  CameraView(const data::CameraCalibration& calibration, const std::string& source)
      : CameraView(calibration, Options{}, source) {}
  ~CameraView();
  CameraView(CameraView&&) noexcept;
  CameraView& operator=(CameraView&&) noexcept;

  const std::string& name() const { return name_; }
  const PinholeCamera& pinhole() const { return pinhole_; }  // undistorted (and scaled) intrinsics
  bool distorted() const { return distorted_; }
  int source_width() const { return source_width_; }
  int source_height() const { return source_height_; }

  // The camera's own image (source size) → the pinhole's image (undistorted, scaled). Bilinear; a pixel whose
  // source lies outside the image is 0. InputError naming `what` when the size is not the calibrated one.
  Image undistort(const Image& image, const std::string& what) const;
  // The same for a mask (one 0/1 value per pixel, nearest neighbour).
  std::vector<float> undistort_mask(const std::vector<float>& mask, int width, int height, const std::string& what) const;

 private:
  struct Maps;
  std::string name_;
  PinholeCamera pinhole_;
  bool distorted_ = false;
  int source_width_ = 0, source_height_ = 0;
  std::unique_ptr<Maps> maps_;
};

// The calibration's camera called `name`; InputError naming `source` and the names it has otherwise.
const data::CameraCalibration& find_camera(const data::Calibration& calibration, const std::string& name,
                                           const std::string& source);

// A PinholeCamera straight from a calibration (its matrix as it is, distortion ignored), for rendering new views.
PinholeCamera pinhole_of(const data::CameraCalibration& calibration, double near = 10.0);

// Pixel of world point X through `camera` (u = fx x/z + cx, ...); z ≤ 0 gives NaN.
std::array<double, 2> project(const PinholeCamera& camera, const std::array<double, 3>& X);

// Reads an 8- or 16-bit PNG/JPEG colour (or grey) image as RGB in [0, 1]. InputError naming the file when it cannot
// be read or when (expected_width, expected_height) are given (> 0) and its size differs.
Image read_image(const std::string& path, int expected_width = 0, int expected_height = 0);
// A mask image: 1 where the pixel is non-zero. Same checks.
std::vector<float> read_mask(const std::string& path, int expected_width, int expected_height);
// Writes an RGB image (values clamped to [0, 1]) as an 8-bit PNG, to a temporary name then renamed.
void write_png(const std::string& path, const Image& image);
// OpenEXR (through OpenCV), float32, to a temporary name then renamed: RGBA (channels R G B A) from an image and
// its alpha (height·width), and a one-channel map (depth in mm).
void write_exr_rgba(const std::string& path, const Image& image, const std::vector<float>& alpha);
void write_exr_map(const std::string& path, int width, int height, const std::vector<float>& values);

}  // namespace ratbody::splat
