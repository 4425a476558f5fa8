// The fuzzed readers: see targets.hpp. Inputs are written to a file in a scratch folder of this process, under
// the extension the reader expects, and read back through the public API, as the CLI reads a user's file.
#include "fuzz/targets.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>

#include "ratbody/data/calibration.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/error.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/io/surface.hpp"

#ifndef RATBODY_SOURCE_DIR
#error "RATBODY_SOURCE_DIR must name the source tree (for assets/maps and tests/fuzz/dataset_template)"
#endif

namespace ratbody::fuzz {
namespace fs = std::filesystem;

namespace {

struct Scratch {
  std::string dir;
  Scratch() {
    std::string tmpl = (fs::temp_directory_path() / "ratbody_fuzz_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) std::abort();
    dir = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

std::string write_input(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path;
}

std::string text_of(const uint8_t* data, size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

// The map the project ships for a skeleton (assets/maps/), read once.
const io::KeypointMap& shipped_map(const char* file) {
  static std::map<std::string, io::KeypointMap> maps;
  auto it = maps.find(file);
  if (it == maps.end()) it = maps.emplace(file, io::read_keypoint_map(std::string(RATBODY_SOURCE_DIR) + "/assets/maps/" + file)).first;
  return it->second;
}

// A reader's refusal is the expected outcome for most inputs; everything else propagates.
template <class Fn>
void refused_or_read(Fn&& read) {
  try {
    read();
  } catch (const InputError&) {
  }
}

// libhdf5 keeps some of its own allocations when it meets a malformed file (leaks inside H5Dopen2's error path,
// suppressed in tests/fuzz/lsan.supp); what is ratbody's to close, it must close: after a reader returns or throws,
// no HDF5 file, group, dataset, type, space or attribute it opened may still be open.
void expect_no_open_hdf5_ids(const char* what) {
  const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open != 0) {
    std::fprintf(stderr, "%s: %zd HDF5 identifiers left open by the reader\n", what, open);
    std::abort();
  }
}

void keypoints_file(const char* name, io::KeypointFormat format, const io::KeypointMap* map, const uint8_t* d, size_t n) {
  const std::string path = write_input(name, d, n);
  refused_or_read([&] {
    io::read_keypoints(path, format, map ? std::optional<io::KeypointMap>(*map) : std::nullopt);
  });
  // The same file with the units and up axis stated: the checks that refused it above no longer stand in the way.
  refused_or_read([&] {
    io::KeypointReadOptions o;
    o.units = io::Units::mm;
    o.up = io::UpAxis::pos_y;
    o.min_score = 0.5;
    io::read_keypoints(path, format, map ? std::optional<io::KeypointMap>(*map) : std::nullopt, o);
  });
  expect_no_open_hdf5_ids(name);
}

void anipose_csv(const uint8_t* d, size_t n) { keypoints_file("pose-3d.csv", io::KeypointFormat::anipose, nullptr, d, n); }
void dlc_csv(const uint8_t* d, size_t n) { keypoints_file("dlc3d.csv", io::KeypointFormat::dlc, nullptr, d, n); }
void dlc_h5(const uint8_t* d, size_t n) {
  keypoints_file("dlc3d.h5", io::KeypointFormat::dlc, &shipped_map("anipose_dlc_rat_example.json"), d, n);
}
void sleap_h5(const uint8_t* d, size_t n) {
  keypoints_file("points3d.h5", io::KeypointFormat::sleap, &shipped_map("sleap_mouse34.json"), d, n);
}
void dannce_mat(const uint8_t* d, size_t n) {
  keypoints_file("save_data_AVG.mat", io::KeypointFormat::dannce, &shipped_map("dannce_mouse22.json"), d, n);
}
void keypoints_auto(const uint8_t* d, size_t n) {
  // Format detection by the first line, then whichever reader it picks.
  keypoints_file("keypoints_auto.csv", io::KeypointFormat::automatic, nullptr, d, n);
}

void keypoint_map(const uint8_t* d, size_t n) { refused_or_read([&] { io::parse_keypoint_map(text_of(d, n), "fuzz.json"); }); }

void calibration_toml(const uint8_t* d, size_t n) {
  refused_or_read([&] {
    const data::Calibration c = data::parse_calibration(text_of(d, n), "fuzz.toml");
    // What was read writes out and reads back.
    (void)data::parse_calibration(data::format_calibration(c), "fuzz-again.toml");
  });
}

// The dataset folder: the first byte picks which of its files the rest replaces in a small valid dataset
// (tests/fuzz/dataset_template/, made by `ratbody import`); the others stay as they are.
constexpr const char* kDatasetFiles[] = {"dataset.json", "individuals.csv", "keypoints.csv", "markers.csv",
                                         "splits.json",  "calibration.toml", "truth_markers.csv"};
void dataset_folder(const uint8_t* d, size_t n) {
  if (n == 0) return;
  const std::string dir = scratch_dir() + "/dataset";
  static bool copied = false;
  const fs::path tmpl = fs::path(RATBODY_SOURCE_DIR) / "tests/fuzz/dataset_template";
  const size_t which = d[0] % std::size(kDatasetFiles);
  // Every file back as in the template, then the chosen one replaced.
  if (!copied) fs::create_directories(dir), copied = true;
  for (const char* f : kDatasetFiles) {
    std::error_code ec;
    fs::remove(fs::path(dir) / f, ec);
    if (fs::exists(tmpl / f)) fs::copy_file(tmpl / f, fs::path(dir) / f);
  }
  std::ofstream(fs::path(dir) / kDatasetFiles[which], std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(d + 1), std::streamsize(n - 1));
  refused_or_read([&] {
    const data::Dataset ds = data::read_dataset(dir);
    (void)data::read_truth_markers(dir, ds);
    (void)io::read_keypoints(dir, io::KeypointFormat::ratbody);
  });
}

void safetensors(const uint8_t* d, size_t n) {
  const std::string path = write_input("model.safetensors", d, n);
  refused_or_read([&] { (void)io::read_safetensors(path); });
}

void ply(const uint8_t* d, size_t n) {
  std::istringstream is(text_of(d, n));
  refused_or_read([&] { (void)geom::read_ply(is, "fuzz.ply"); });
}

void obj(const uint8_t* d, size_t n) {
  const std::string path = write_input("mesh.obj", d, n);
  refused_or_read([&] { (void)geom::read_obj(path); });
}

void surface_csv(const uint8_t* d, size_t n) {
  const std::string path = write_input("surface.csv", d, n);
  refused_or_read([&] { (void)io::read_surface_csv(path); });
}

void surface_h5(const uint8_t* d, size_t n) {
  const std::string path = write_input("surface.h5", d, n);
  refused_or_read([&] { (void)io::read_surface_h5(path); });
  expect_no_open_hdf5_ids("surface.h5");
}

}  // namespace

const std::string& scratch_dir() {
  static const Scratch s;
  return s.dir;
}

const std::vector<Target>& targets() {
  static const std::vector<Target> all = {
      {"anipose_csv", "Anipose pose-3d CSV (read_keypoints, format anipose)", anipose_csv},
      {"dlc_csv", "DeepLabCut 3D CSV (read_keypoints, format dlc)", dlc_csv},
      {"dlc_h5", "DeepLabCut 3D HDF5 (read_keypoints, format dlc, the shipped DLC map)", dlc_h5},
      {"sleap_h5", "sleap-anipose points3d.h5 (read_keypoints, format sleap, sleap_mouse34 map)", sleap_h5},
      {"dannce_mat", "DANNCE predictions .mat, v5 and v7.3 (read_keypoints, format dannce, dannce_mouse22 map)", dannce_mat},
      {"keypoints_auto", "a .csv whose format is detected (detect_keypoint_format, then its reader)", keypoints_auto},
      {"keypoint_map", "keypoint map JSON (parse_keypoint_map)", keypoint_map},
      {"dataset_folder", "a dataset folder's files (read_dataset, read_truth_markers, read_keypoints ratbody)", dataset_folder},
      {"calibration_toml", "calibration TOML (parse_calibration, then format and parse again)", calibration_toml},
      {"safetensors", "safetensors model file (read_safetensors)", safetensors},
      {"ply", "PLY mesh, ASCII and binary (read_ply)", ply},
      {"obj", "OBJ mesh (read_obj)", obj},
      {"surface_csv", "ratbody surface.csv (read_surface_csv)", surface_csv},
      {"surface_h5", "ratbody surface.h5 (read_surface_h5)", surface_h5},
  };
  return all;
}

const Target* find_target(const std::string& name) {
  for (const auto& t : targets())
    if (name == t.name) return &t;
  return nullptr;
}

}  // namespace ratbody::fuzz
