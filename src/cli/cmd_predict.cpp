// ratbody predict: body surface points (and optionally whole surfaces) from a lab's 3D keypoint file.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/smoothing_choice.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/surface.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/new_rat.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;

int run(const std::vector<std::string>& argv) {
  Args a("predict", "Predict body surface points from 3D keypoints (docs/input-formats.md) with a trained model.");
  a.option("model", "", "model file from `ratbody train`")
      .option("keypoints", "", "keypoint file: Anipose CSV, DANNCE .mat, sleap-anipose .h5, DLC .csv/.h5, or a ratbody dataset")
      .option("format", "auto", "auto | ratbody | anipose | dannce | sleap | dlc")
      .option("map", "", "keypoint map (JSON, assets/maps/) naming which of the file's points is which keypoint")
      .option("units", "auto", "auto (check the file is in mm) | mm | cm | m (convert)")
      .option("up", "auto", "auto (check +z is up) | +z | -z | +y | -y | +x | -x (the file's up axis)")
      .option("min-score", "0", "points scored below this are missing")
      .option("track", "0", "sleap-anipose: which track")
      .option("session", "", "ratbody dataset: which session")
      .option("individual", "", "the rat: a ratbody dataset's individual, or a name for this rat (default: rat)")
      .option("out", "", "output directory: surface.csv, surface.h5, points/*.ply (and meshes/*.ply)")
      .flag("meshes", "also write a whole surface per frame (S̃'s faces, ARAP-fitted to the predicted points)")
      .option("new-rat-guises", "1", "1: a rat the model has not met has each point predicted with the C, T of the met rat that carries its bead, at its size; 0: every point with the met rats' mean");
  add_smoothing_option(a);
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  const SmoothingRequest smoothing = smoothing_request(a, "predict");
  const std::string model_path = a.required("model"), kp_path = a.required("keypoints"), out = a.required("out");
  const long guises_flag = a.integer("new-rat-guises");
  if (guises_flag != 0 && guises_flag != 1) throw BadInput("predict: --new-rat-guises must be 0 or 1");
  io::KeypointReadOptions ko;
  ko.units = io::parse_units(a.str("units"));
  ko.up = io::parse_up_axis(a.str("up"));
  ko.min_score = a.number("min-score");
  ko.track = static_cast<int>(a.integer("track"));
  ko.session = a.str("session");
  ko.individual = a.str("individual");
  std::optional<io::KeypointMap> map;
  if (a.given("map")) map = io::read_keypoint_map(a.str("map"));
  const io::KeypointTrack kp = io::read_keypoints(kp_path, io::parse_keypoint_format(a.str("format")), map, ko);
  std::printf("predict: %s (%s, %s, up %s): %zu frames\n", kp_path.c_str(), kp.source_format.c_str(), kp.source_units.c_str(),
              kp.source_up.c_str(), kp.num_frames());

  auto be = backend_from(a, "predict");
  auto m = model::load_checkpoint(model_path, *be);
  auto& cm = m->canonical();
  if (kp.keypoint_names != cm.keypoint_names) throw BadInput(kp_path + ": keypoints differ from the model's");
  const std::string rat = ko.individual.empty() ? "rat" : ko.individual;
  std::vector<model::Frame> frames;
  for (size_t f = 0; f < kp.num_frames(); ++f) {
    model::Frame fr;
    fr.session = "predict", fr.individual = rat, fr.frame = kp.frames[f];
    fr.keypoints = Eigen::MatrixXd::Zero(cm.K(), 3);
    fr.observed.assign(cm.K(), false);
    for (int k = 0; k < cm.K(); ++k)
      if (kp.is_observed(f, k)) {
        fr.observed[k] = true;
        for (int c = 0; c < 3; ++c) fr.keypoints(k, c) = kp.point(f, k)[c];
      }
    frames.push_back(std::move(fr));
  }
  smooth_as_asked(smoothing, "predict", cm.keypoint_names, frames);
  std::vector<model::Guise> guises;  // a new rat's points, each in the guise of the met rat whose bead it is
  if (cm.rat_index(rat) < 0) {
    const std::vector<model::RatParams> met = cm.rats;
    cm.rats.push_back(cm.new_rat_params(rat, frames, met));
    if (guises_flag == 1) guises = model::new_rat_guises(cm, rat, cm.rats.back().size, met);
    std::printf("predict: %s is new to the model: size %.3f from keypoint lengths, C and T from the %zu rat%s it met", rat.c_str(),
                cm.rats.back().size, met.size(), met.size() == 1 ? "" : "s");
    if (!guises.empty())
      std::printf(", %zu of its %d points each in the guise of the rat that carries its bead (%zu guise%s)",
                  cm.N() - model::points_in_no_guise(cm.N(), guises).size(), cm.N(), guises.size(), guises.size() == 1 ? "" : "s");
    std::printf(" (no masks: no test-time optimisation)\n");
  }
  int skipped = 0;
  const auto prepared = m->prepare(frames, &skipped);
  auto points = m->predict_world(prepared);
  model::predict_in_guises(*m, cm.rat_index(rat), guises, frames, prepared, points);

  // Every frame of the file is in the outputs; a frame that could not be predicted has no valid points.
  io::SurfaceTrack s;
  s.point_names = cm.point_names;
  s.frames = kp.frames;
  const size_t N = cm.N();
  s.xyz.assign(kp.num_frames() * N * 3, std::nanf(""));
  s.valid.assign(kp.num_frames() * N, 0);
  std::map<int, size_t> row_of;
  for (size_t f = 0; f < kp.num_frames(); ++f) row_of[kp.frames[f]] = f;
  for (size_t k = 0; k < prepared.size(); ++k) {
    const size_t f = row_of.at(prepared[k].frame);
    for (size_t j = 0; j < N; ++j) {
      s.valid[f * N + j] = 1;
      for (int c = 0; c < 3; ++c) s.xyz[(f * N + j) * 3 + c] = float(points[k](j, c));
    }
  }
  if (skipped == 0) s.valid.clear();
  fs::create_directories(out);
  io::write_surface_csv((fs::path(out) / "surface.csv").string(), s);
  io::write_surface_h5((fs::path(out) / "surface.h5").string(), s);
  const auto plys = io::write_surface_ply_points((fs::path(out) / "points").string(), "points", s);
  std::printf("predict: %zu frames predicted, %d without enough keypoints; wrote %s/surface.csv, surface.h5, %zu point clouds\n",
              prepared.size(), skipped, out.c_str(), plys.size());
  if (a.on("meshes")) {
    const auto V = model::dense_surfaces(cm, prepared, points);
    io::SurfaceTrack ms;
    for (int v = 0; v < cm.surface.num_vertices(); ++v) ms.point_names.push_back("v" + std::to_string(v));
    std::vector<int> faces;
    for (int f = 0; f < cm.surface.num_faces(); ++f)
      for (int c = 0; c < 3; ++c) faces.push_back(cm.surface.F(f, c));
    for (size_t k = 0; k < prepared.size(); ++k) {
      ms.frames.push_back(prepared[k].frame);
      for (Eigen::Index v = 0; v < V[k].rows(); ++v)
        for (int c = 0; c < 3; ++c) ms.xyz.push_back(float(V[k](v, c)));
    }
    const auto meshes = io::write_surface_ply_meshes((fs::path(out) / "meshes").string(), "mesh", ms, faces);
    std::printf("predict: wrote %zu meshes (%d vertices, %d faces each) in %s/meshes\n", meshes.size(),
                cm.surface.num_vertices(), cm.surface.num_faces(), out.c_str());
  }
  return kExitOk;
}

const CommandRegistration registration("predict", {"predict body surface points from a lab's 3D keypoint file", run});

}  // namespace
}  // namespace ratbody::cli
