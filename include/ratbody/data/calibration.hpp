// Multi-camera calibration in Anipose's calibration.toml format: one [cam_N] table per camera with name,
// size [w, h], matrix (3x3 intrinsics), distortions (5, OpenCV k1 k2 p1 p2 k3), rotation (Rodrigues vector)
// and translation, world -> camera x = R X + t; an optional [metadata] table. The reader is strict: anything
// else is an InputError naming the file and line.
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

namespace ratbody::data {

struct CameraCalibration {
  std::string name;
  int width = 0, height = 0;
  std::array<std::array<double, 3>, 3> matrix{};
  std::array<double, 5> distortions{};
  std::array<double, 3> rotation{};     // Rodrigues
  std::array<double, 3> translation{};  // mm in ratbody's files
};

struct Calibration {
  std::vector<CameraCalibration> cameras;           // in cam_N order
  std::map<std::string, std::string> metadata;      // [metadata] key -> the value's TOML text, kept verbatim
};

Calibration parse_calibration(const std::string& text, const std::string& source);
Calibration read_calibration(const std::string& path);
std::string format_calibration(const Calibration& c);
// Writes to a temporary name, then renames.
void write_calibration(const std::string& path, const Calibration& c);

}  // namespace ratbody::data
