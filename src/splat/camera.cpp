// GaussianRat's cameras and images (include/ratbody/splat/camera.hpp).
#include "ratbody/splat/camera.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"

namespace ratbody::splat {
namespace {

cv::Matx33d matrix_of(const data::CameraCalibration& c) {
  cv::Matx33d K;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) K(i, j) = c.matrix[i][j];
  return K;
}

void set_extrinsics(PinholeCamera& p, const data::CameraCalibration& c) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(c.rotation[0], c.rotation[1], c.rotation[2]), R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.R[3 * i + j] = R(i, j);
  for (int i = 0; i < 3; ++i) p.t[i] = c.translation[i];
}

void check_calibration(const data::CameraCalibration& c, const std::string& source) {
  const std::string where = source + ": camera " + c.name;
  if (c.width <= 0 || c.height <= 0) throw InputError(where + ": size must be positive");
  const auto& m = c.matrix;
  if (!(m[0][0] > 0 && m[1][1] > 0)) throw InputError(where + ": matrix has a focal length that is not positive");
  if (m[1][0] != 0 || m[2][0] != 0 || m[2][1] != 0 || m[2][2] != 1)
    throw InputError(where + ": matrix is not an upper-triangular intrinsic matrix with m[2][2] = 1");
  if (m[0][1] != 0) throw InputError(where + ": matrix has a skew (the pinhole has none)");
  for (double d : c.distortions)
    if (!std::isfinite(d)) throw InputError(where + ": distortions are not finite");
}

}  // namespace

struct CameraView::Maps {
  cv::Mat map_x, map_y;  // source-size undistortion maps (CV_32FC1); empty without distortion
  cv::Size target;       // after scaling

  // A source-size image undistorted (when the camera has distortion; `interpolation` for the remap) and brought
  // to the target size by area averaging: a new matrix, never a view of `src`.
  cv::Mat apply(const cv::Mat& src, bool distorted, int interpolation) const {
    cv::Mat und;
    if (distorted)
      cv::remap(src, und, map_x, map_y, interpolation, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    else
      und = src;
    cv::Mat out;
    if (target != und.size())
      cv::resize(und, out, target, 0, 0, cv::INTER_AREA);
    else
      out = und.clone();
    return out;
  }
};

CameraView::CameraView(const data::CameraCalibration& c, const Options& o, const std::string& source)
    : name_(c.name), source_width_(c.width), source_height_(c.height), maps_(std::make_unique<Maps>()) {
  check_calibration(c, source);
  if (!(o.scale > 0 && o.scale <= 1)) throw InputError(source + ": camera " + c.name + ": scale must be in (0, 1]");
  if (!(o.alpha >= 0 && o.alpha <= 1)) throw InputError(source + ": camera " + c.name + ": alpha must be in [0, 1]");
  const cv::Matx33d K = matrix_of(c);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << c.distortions[0], c.distortions[1], c.distortions[2],
                        c.distortions[3], c.distortions[4]);
  const cv::Size size(c.width, c.height);
  distorted_ = false;
  for (double d : c.distortions) distorted_ |= d != 0;
  cv::Matx33d Knew = K;
  if (distorted_) {
    Knew = cv::Matx33d(cv::getOptimalNewCameraMatrix(K, dist, size, o.alpha, size));
    cv::initUndistortRectifyMap(K, dist, cv::Matx33d::eye(), Knew, size, CV_32FC1, maps_->map_x, maps_->map_y);
  }
  const int tw = std::max(1, static_cast<int>(std::lround(c.width * o.scale)));
  const int th = std::max(1, static_cast<int>(std::lround(c.height * o.scale)));
  maps_->target = cv::Size(tw, th);
  const double sx = double(tw) / c.width, sy = double(th) / c.height;
  pinhole_.width = static_cast<uint32_t>(tw);
  pinhole_.height = static_cast<uint32_t>(th);
  pinhole_.fx = Knew(0, 0) * sx;
  pinhole_.fy = Knew(1, 1) * sy;
  pinhole_.cx = (Knew(0, 2) + 0.5) * sx - 0.5;
  pinhole_.cy = (Knew(1, 2) + 0.5) * sy - 0.5;
  pinhole_.near = o.near;
  set_extrinsics(pinhole_, c);
  pinhole_ = with_image_clamp(pinhole_);  // the full undistorted image's: training crops of it keep them
}

CameraView::~CameraView() = default;
CameraView::CameraView(CameraView&&) noexcept = default;
CameraView& CameraView::operator=(CameraView&&) noexcept = default;

Image CameraView::undistort(const Image& image, const std::string& what) const {
  if (image.width != source_width_ || image.height != source_height_)
    throw InputError(what + ": image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                     ", camera " + name_ + " is calibrated at " + std::to_string(source_width_) + "x" +
                     std::to_string(source_height_));
  if (image.rgb.size() != size_t(image.width) * image.height * 3)
    throw InputError(what + ": image data does not match its size");
  const cv::Mat src(image.height, image.width, CV_32FC3, const_cast<float*>(image.rgb.data()));
  const cv::Mat out = maps_->apply(src, distorted_, cv::INTER_LINEAR);
  Image r;
  r.width = out.cols;
  r.height = out.rows;
  r.rgb.assign(out.ptr<float>(), out.ptr<float>() + size_t(out.cols) * out.rows * 3);
  return r;
}

std::vector<float> CameraView::undistort_mask(const std::vector<float>& mask, int width, int height,
                                              const std::string& what) const {
  if (width != source_width_ || height != source_height_)
    throw InputError(what + ": mask is " + std::to_string(width) + "x" + std::to_string(height) + ", camera " + name_ +
                     " is calibrated at " + std::to_string(source_width_) + "x" + std::to_string(source_height_));
  if (mask.size() != size_t(width) * height) throw InputError(what + ": mask data does not match its size");
  const cv::Mat src(height, width, CV_32FC1, const_cast<float*>(mask.data()));
  const cv::Mat out = maps_->apply(src, distorted_, cv::INTER_NEAREST);
  std::vector<float> r(size_t(out.cols) * out.rows);
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) r[size_t(y) * out.cols + x] = out.at<float>(y, x) >= 0.5f ? 1.0f : 0.0f;
  return r;
}

const data::CameraCalibration& find_camera(const data::Calibration& calibration, const std::string& name,
                                           const std::string& source) {
  std::string names;
  for (const auto& c : calibration.cameras) {
    if (c.name == name) return c;
    names += (names.empty() ? "" : ", ") + c.name;
  }
  throw InputError(source + ": no camera named '" + name + "' (it has " + (names.empty() ? "none" : names) + ")");
}

PinholeCamera pinhole_of(const data::CameraCalibration& c, double near) {
  check_calibration(c, "calibration");
  PinholeCamera p;
  p.width = static_cast<uint32_t>(c.width);
  p.height = static_cast<uint32_t>(c.height);
  p.fx = c.matrix[0][0];
  p.fy = c.matrix[1][1];
  p.cx = c.matrix[0][2];
  p.cy = c.matrix[1][2];
  p.near = near;
  set_extrinsics(p, c);
  return with_image_clamp(p);  // the full image's: render's crops and resized copies keep them
}

std::array<double, 2> project(const PinholeCamera& c, const std::array<double, 3>& X) {
  double xc[3];
  for (int i = 0; i < 3; ++i) xc[i] = c.R[3 * i] * X[0] + c.R[3 * i + 1] * X[1] + c.R[3 * i + 2] * X[2] + c.t[i];
  if (!(xc[2] > 0)) return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  return {c.fx * xc[0] / xc[2] + c.cx, c.fy * xc[1] / xc[2] + c.cy};
}

namespace {
cv::Mat read_any(const std::string& path, int expected_width, int expected_height) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such image file");
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path + ": cannot be read as an image");
  if (expected_width > 0 && expected_height > 0 && (m.cols != expected_width || m.rows != expected_height))
    throw InputError(path + ": image is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + ", expected " +
                     std::to_string(expected_width) + "x" + std::to_string(expected_height));
  double range = 1;
  switch (m.depth()) {
    case CV_8U: range = 255; break;
    case CV_16U: range = 65535; break;
    case CV_32F: range = 1; break;
    default: throw InputError(path + ": unsupported pixel depth (8-bit, 16-bit or float images only)");
  }
  cv::Mat f;
  m.convertTo(f, CV_32F, 1.0 / range);
  return f;
}
}  // namespace

Image read_image(const std::string& path, int expected_width, int expected_height) {
  cv::Mat f = read_any(path, expected_width, expected_height);
  cv::Mat rgb;
  switch (f.channels()) {
    case 1: cv::cvtColor(f, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(f, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(f, rgb, cv::COLOR_BGRA2RGB); break;
    default: throw InputError(path + ": " + std::to_string(f.channels()) + " channels (1, 3 or 4 expected)");
  }
  Image r;
  r.width = rgb.cols;
  r.height = rgb.rows;
  r.rgb.resize(size_t(r.width) * r.height * 3);
  for (int y = 0; y < rgb.rows; ++y) {
    const float* row = rgb.ptr<float>(y);
    std::copy(row, row + size_t(r.width) * 3, r.rgb.begin() + size_t(y) * r.width * 3);
  }
  return r;
}

std::vector<float> read_mask(const std::string& path, int expected_width, int expected_height) {
  cv::Mat f = read_any(path, expected_width, expected_height);
  std::vector<float> r(size_t(f.cols) * f.rows);
  const int ch = f.channels();
  for (int y = 0; y < f.rows; ++y) {
    const float* row = f.ptr<float>(y);
    for (int x = 0; x < f.cols; ++x) {
      bool on = false;
      for (int c = 0; c < std::min(ch, 3); ++c) on |= row[x * ch + c] > 0;
      r[size_t(y) * f.cols + x] = on ? 1.0f : 0.0f;
    }
  }
  return r;
}

void write_png(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != size_t(image.width) * image.height * 3)
    throw InputError(path + ": image data does not match its size");
  cv::Mat m(image.height, image.width, CV_8UC3);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const float v = image.rgb[(size_t(y) * image.width + x) * 3 + c];
        const float cl = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
        m.at<cv::Vec3b>(y, x)[2 - c] = static_cast<unsigned char>(std::lround(cl * 255));
      }
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", m, bytes)) throw InputError(path + ": PNG encoding failed");
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

namespace {
void write_exr(const std::string& path, const cv::Mat& m) {
  const std::filesystem::path p(path);
  if (p.extension() != ".exr") throw InputError(path + ": an EXR file's name must end in .exr");
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  write_file_atomically_via(path, [&](const std::string& tmp) {
    try {
      return cv::imwrite(tmp, m);
    } catch (const cv::Exception&) {
      throw InputError(path + ": cannot be written as OpenEXR");
    }
  });
}
}  // namespace

void write_exr_rgba(const std::string& path, const Image& image, const std::vector<float>& alpha) {
  const size_t n = size_t(image.width) * image.height;
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != 3 * n || alpha.size() != n)
    throw InputError(path + ": image and alpha sizes disagree");
  cv::Mat m(image.height, image.width, CV_32FC4);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const size_t i = size_t(y) * image.width + x;
      m.at<cv::Vec4f>(y, x) = cv::Vec4f(image.rgb[3 * i + 2], image.rgb[3 * i + 1], image.rgb[3 * i], alpha[i]);  // BGRA
    }
  write_exr(path, m);
}

void write_exr_map(const std::string& path, int width, int height, const std::vector<float>& values) {
  if (width <= 0 || height <= 0 || values.size() != size_t(width) * height) throw InputError(path + ": map size disagrees");
  cv::Mat m(height, width, CV_32FC1, const_cast<float*>(values.data()));
  write_exr(path, m);
}

}  // namespace ratbody::splat
