// One session of `ratbody predict` (src/cli/predict_session.hpp).
#include "cli/predict_session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "cli/progress.hpp"
#include "cli/version.hpp"
#include "ratbody/atomic_file.hpp"
#include "ratbody/io/keypoint_stream.hpp"
#include "ratbody/io/surface.hpp"
#include "ratbody/model/point_locations.hpp"
#include "ratbody/model/predict_sequence.hpp"

namespace ratbody::cli {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

// How surface.json and the summary line name the floor and the landmarks.
std::string floor_text(const model::FloorBound& f) {
  using S = model::FloorBound::Source;
  if (f.source == S::none) return "none";
  if (f.source == S::lowest_paw) return "the lowest observed paw of each frame";
  char b[64];
  std::snprintf(b, sizeof b, "stated, z = %g mm", f.z_mm);
  return b;
}

std::string landmark_text(const io::KeypointMap& map) {
  std::string t;
  for (const auto& [landmark, point] : map.landmarks) t += (t.empty() ? "" : ", ") + landmark + " = " + point;
  return t;
}

// Frames predicted at once: the progress line moves per chunk (every few seconds), and meshes are written per
// chunk instead of being held for the whole session (the results do not depend on it: model/predict_sequence.hpp).
constexpr size_t kChunkFrames = 256;

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::string units_conversion(const std::string& units) {
  if (units == "cm") return "cm to mm (x 10)";
  if (units == "m") return "m to mm (x 1000)";
  return "none";
}

// The model's keypoints that the map gives (all of them without a map: the file has the model's names).
std::vector<bool> given_by_map(const model::CanonicalModel& cm, const PredictSettings& s) {
  std::vector<bool> given(cm.K(), true);
  if (!s.map) return given;
  for (int k = 0; k < cm.K(); ++k) {
    const auto it = std::find(io::kModelKeypoints.begin(), io::kModelKeypoints.end(), cm.keypoint_names[k]);
    given[k] = it != io::kModelKeypoints.end() && !s.map->sources[static_cast<size_t>(it - io::kModelKeypoints.begin())].empty();
  }
  return given;
}

}  // namespace

void check_map_gives_model_keypoints(const model::CanonicalModel& cm, const PredictSettings& s) {
  const std::string model = "--model " + s.model_path;
  for (const auto& n : cm.keypoint_names)
    if (std::find(io::kModelKeypoints.begin(), io::kModelKeypoints.end(), n) == io::kModelKeypoints.end())
      throw BadInput(model + ": its keypoint '" + n + "' is none of the keypoints a keypoint file is read into (" +
                     joined(io::model_keypoint_names()) + ")");
  if (!s.map) return;
  const auto given = given_by_map(cm, s);
  std::vector<std::string> yes, no;
  for (int k = 0; k < cm.K(); ++k) (given[k] ? yes : no).push_back(cm.keypoint_names[k]);
  const std::string map = "--map " + s.map_path;
  if (yes.size() < 3)
    throw BadInput(map + ": gives " + std::to_string(yes.size()) + " of the model's keypoints (" + (yes.empty() ? "none" : joined(yes)) +
                   "); the model needs at least 3: map the file's points to some of " + joined(no));
  bool head = false, rear = false, lateral = false;
  for (int i : cm.roles.head) head |= given[i];
  for (int i : cm.roles.rear) rear |= given[i];
  for (const auto& [l, r] : cm.roles.lateral) lateral |= given[l] && given[r];
  if (!(head && rear) && !lateral)
    throw BadInput(map + ": gives " + joined(yes) + " of the model's keypoints, which cannot say where the rat faces: " +
                   "the model needs a head keypoint and the tail base, or a left/right pair (ears, hind paws)");
  if (!no.empty())
    std::printf("predict: %s gives no %s of the model's keypoints: they are missing in every frame\n", s.map_path.c_str(),
                joined(no).c_str());
}

SessionResult predict_session(const std::vector<model::RatBodyFormer*>& models, const PredictSettings& st, const SessionInput& in,
                              const fs::path& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const model::CanonicalModel& cm = models.front()->canonical();
  for (auto* m : models) m->apply_novelty_gate(st.novelty_gate);
  // The file a chunk at a time (io/keypoint_stream.hpp: the CSV formats; the others are read whole): the model's
  // keypoints and the map's surface landmarks, with read_keypoints' checks, done before any work.
  io::KeypointStream stream(in.path, st.format, st.map, st.read, st.map && st.meshes);
  const io::KeypointTrack& kp = stream.about();  // names, every frame number, what the file is; no points
  const size_t in_file = kp.num_frames();
  std::vector<int> frames;  // the frames predicted: the file's, or those of the range, in file order
  for (int f : kp.frames)
    if (!st.frames || st.frames->contains(f)) frames.push_back(f);
  if (frames.empty()) {
    const auto [lo, hi] = std::minmax_element(kp.frames.begin(), kp.frames.end());
    throw BadInput(in.path + ": --frames " + st.frames->text() + " holds none of its frames (they are numbered " + std::to_string(*lo) +
                   " to " + std::to_string(*hi) + ")");
  }
  std::printf("predict: %s (%s, %s, up %s): %zu frames%s\n", in.path.c_str(), kp.source_format.c_str(), kp.source_units.c_str(),
              kp.source_up.c_str(), frames.size(),
              st.frames ? (" of " + std::to_string(in_file) + " (--frames " + st.frames->text() + ")").c_str() : "");

  // The model's keypoints, by name, from the file's (NaN where a keypoint is missing).
  const size_t N = cm.N();
  std::vector<size_t> column(static_cast<size_t>(cm.K()));
  for (int k = 0; k < cm.K(); ++k) {
    const auto it = std::find(kp.keypoint_names.begin(), kp.keypoint_names.end(), cm.keypoint_names[k]);
    if (it == kp.keypoint_names.end()) throw BadInput(in.path + ": has no keypoint " + cm.keypoint_names[k] + ", which the model uses");
    column[static_cast<size_t>(k)] = static_cast<size_t>(it - kp.keypoint_names.begin());
  }
  model::KeypointChunks seq;
  seq.frames = frames;
  seq.landmark_names = stream.landmark_names();
  seq.rewind = [&] { stream.rewind(); };
  seq.next = [&](size_t n, model::KeypointSequence& out) {
    out.frames.clear(), out.xyz.clear(), out.landmark_xyz.clear();
    out.landmark_names = seq.landmark_names;
    io::KeypointTrack part, marks;
    const size_t K = static_cast<size_t>(cm.K()), L = seq.landmark_names.size();
    while (out.frames.size() < n && stream.next(n - out.frames.size(), part, L > 0 ? &marks : nullptr))
      for (size_t f = 0; f < part.num_frames(); ++f) {
        if (st.frames && !st.frames->contains(part.frames[f])) continue;
        out.frames.push_back(part.frames[f]);
        for (size_t k = 0; k < K; ++k)
          for (int c = 0; c < 3; ++c)
            out.xyz.push_back(part.is_observed(f, column[k]) ? double(part.point(f, column[k])[c]) : std::nan(""));
        out.landmark_xyz.insert(out.landmark_xyz.end(), marks.xyz.begin() + static_cast<std::ptrdiff_t>(f * L * 3),
                                marks.xyz.begin() + static_cast<std::ptrdiff_t>((f + 1) * L * 3));  // NaN where missing
      }
    return !out.frames.empty();
  };
  model::SequenceOptions o;
  o.floor = st.floor;
  o.session = in.name, o.individual = st.rat;
  o.new_rat_guises = st.guises;
  o.meshes = st.meshes;
  o.chunk_frames = kChunkFrames;
  if (st.smoothing.on) {
    o.smoothing = st.smoothing.automatic ? model::SequenceOptions::Smoothing::automatic : model::SequenceOptions::Smoothing::sigma;
    o.smoothing_sigma_frames = st.smoothing.sigma_frames;
  }

  // Every frame of the file (or the range) is in the outputs; a frame that could not be predicted has no valid
  // points. surface.csv and surface.h5 are written a chunk at a time, as the point clouds and meshes are: a
  // session's points are never held whole (docs/reliability.md, large inputs).
  io::SurfaceStreamWriter surface((dir / "surface.csv").string(), (dir / "surface.h5").string(), cm.point_names, frames,
                                  models.size() > 1);
  size_t plys = 0;
  std::vector<int> faces;
  for (int f = 0; f < cm.surface.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) faces.push_back(cm.surface.F(f, c));
  std::vector<std::string> vertex_names;
  for (int v = 0; v < cm.surface.num_vertices(); ++v) vertex_names.push_back("v" + std::to_string(v));
  SessionResult r;
  size_t meshes = 0;
  Progress progress("predict " + in.name, frames.size());
  size_t advanced = 0;
  o.progress = [&](size_t done, size_t) { progress.advance(done - advanced), advanced = done; };
  std::vector<std::pair<int, float>> novelty;  // per predicted frame (a model that keeps its training poses)
  const model::SequenceSummary sum = model::predict_sequence(models, seq, o, [&](const model::SequenceChunk& c) {
    const size_t nv = static_cast<size_t>(cm.surface.num_vertices());
    if (!c.novelty_mm.empty())
      for (size_t k = 0; k < c.frames.size(); ++k)
        if (c.predicted[k]) novelty.push_back({c.frames[k], c.novelty_mm[k]});
    surface.add(c.first, c.frames.size(), c.points, c.spread_mm, c.predicted);
    io::SurfaceTrack pt;  // the chunk's point clouds (a frame not predicted: an empty one)
    pt.point_names = cm.point_names, pt.frames = c.frames, pt.xyz = c.points;
    if (std::find(c.predicted.begin(), c.predicted.end(), uint8_t{0}) != c.predicted.end())
      for (size_t k = 0; k < c.frames.size(); ++k) pt.valid.insert(pt.valid.end(), N, c.predicted[k] ? 1 : 0);
    plys += io::write_surface_ply_points((dir / "points").string(), "points", pt).size();
    io::SurfaceTrack ms;  // the chunk's meshes, written now: a session's meshes are never held whole
    ms.point_names = vertex_names;
    for (size_t k = 0; k < c.frames.size(); ++k) {
      if (!c.predicted[k]) continue;
      if (st.meshes) {
        ms.frames.push_back(c.frames[k]);
        ms.xyz.insert(ms.xyz.end(), c.vertices.begin() + static_cast<std::ptrdiff_t>(k * nv * 3),
                      c.vertices.begin() + static_cast<std::ptrdiff_t>((k + 1) * nv * 3));
      }
    }
    if (!ms.frames.empty()) meshes += io::write_surface_ply_meshes((dir / "meshes").string(), "mesh", ms, faces).size();
  });
  progress.finish();
  r.frames = sum.frames, r.predicted = sum.predicted;
  r.skipped = static_cast<int>(sum.frames - sum.predicted);
  const bool new_rat = sum.new_rat;
  const double size = sum.size;
  if (!sum.smoothing_sigma_frames.empty()) {
    std::printf("predict: keypoints smoothed in time (local parabola; Gaussian sigma in frames%s):", st.smoothing.automatic ? ", by cross-validation" : "");
    for (int k = 0; k < cm.K(); ++k) std::printf(" %s %.1f", cm.keypoint_names[k].c_str(), sum.smoothing_sigma_frames[k]);
    std::printf("\n");
  }
  if (new_rat) {
    std::printf("predict: %s is new to the model: size %.3f from keypoint lengths, C and T from the %zu rat%s it met", st.rat.c_str(), size,
                cm.rats.size(), cm.rats.size() == 1 ? "" : "s");
    if (sum.guises > 0)
      std::printf(", %d of its %zu points each in the guise of the rat that carries its bead (%d guise%s)", sum.points_in_guises, N, sum.guises,
                  sum.guises == 1 ? "" : "s");
    std::printf(" (no masks: no test-time optimisation)\n");
  }
  if (st.meshes && st.floor.source != model::FloorBound::Source::none)
    std::printf("predict: the floor (%s): %zu of %zu meshes went more than %.0f mm below it before it held them (%zu vertices in all)%s\n",
                floor_text(st.floor).c_str(), sum.frames_through_floor, sum.predicted, st.floor.margin_mm, sum.vertices_through_floor,
                sum.frames_without_floor ? (", " + std::to_string(sum.frames_without_floor) + " without a paw to give it").c_str() : "");
  if (!seq.landmark_names.empty())
    std::printf("predict: the meshes are pulled onto the map's surface landmarks (%s)\n", landmark_text(*st.map).c_str());
  const auto& gate = models.front()->novelty_gate();
  if (gate)
    std::printf("predict: %zu of %zu frames are novel (pose further than %.1f mm from every training pose: the model's validation "
                "frames' 0.9 quantile), %zu not judged (no body frame)%s; per frame in novelty.csv\n",
                sum.novel_frames, sum.predicted, gate->limit_mm, sum.frames_not_judged,
                sum.novelty_gate_applied ? "; --novelty-gate: there the ridge's points" : "");
  else
    std::printf("predict: the model keeps no training poses (trained before they were kept): frames are not checked for novelty\n");
  if (models.size() > 1) std::printf("predict: an ensemble of %zu models: the mean of their points, each point's spread_mm their RMS distance from it\n", models.size());
  if (r.predicted == 0)
    throw BadInput(in.path + ": no frame has enough keypoints to predict (3, and a head and the tail base or a left/right pair)");

  // What the outputs are, in the HDF5 file's attributes and in surface.json.
  const std::string units_how = st.read.units == io::Units::automatic ? "checked" : "stated";
  const std::string up_how = st.read.up == io::UpAxis::automatic ? "checked" : "stated";
  const std::string up_change = kp.source_up == "+z" ? "none" : kp.source_up + " rotated onto +z";
  const auto [lo, hi] = std::minmax_element(frames.begin(), frames.end());
  const std::map<std::string, std::string> attributes = {{"ratbody_version", version()},
                  {"ratbody_commit", commit()},
                  {"model_file", st.model_path},
                  {"map_file", st.map_path},
                  {"map_skeleton", st.map ? st.map->skeleton : ""},
                  {"source_file", fs::absolute(in.path).lexically_normal().string()},
                  {"source_format", kp.source_format},
                  {"source_units", kp.source_units + " (" + units_how + ")"},
                  {"units_conversion", units_conversion(kp.source_units)},
                  {"source_up_axis", kp.source_up + " (" + up_how + ")"},
                  {"up_axis_change", up_change},
                  {"session", in.name},
                  {"individual", st.rat},
                  {"rat_new_to_model", new_rat ? "yes" : "no"},
                  {"rat_size", std::to_string(size)},
                  {"frames_in_file", std::to_string(in_file)},
                  {"frame_count", std::to_string(frames.size())},
                  {"frame_range", st.frames ? st.frames->text() : ""},
                  {"frames_predicted", std::to_string(r.predicted)},
                  {"ensemble_models", std::to_string(models.size())},
                  {"floor", st.meshes ? floor_text(st.floor) : ""},
                  {"surface_landmarks", seq.landmark_names.empty() ? "" : landmark_text(*st.map)}};
  // Where on the body each point is (model/point_locations.hpp), beside its bead id.
  const std::vector<model::PointLocation> locations = model::point_locations(cm);
  std::map<std::string, std::vector<std::string>> point_attributes;
  json location_list = json::array();
  for (size_t j = 0; j < N; ++j) {
    const model::PointLocation& l = locations[j];
    point_attributes["location"].push_back(l.label);
    point_attributes["side"].push_back(model::body_side_name(l.side));
    point_attributes["nearest_landmark"].push_back(l.landmark);
    location_list.push_back({{"point", cm.point_names[j]},
                             {"side", model::body_side_name(l.side)},
                             {"nearest_landmark", l.landmark},
                             {"landmark_mm", std::round(l.landmark_mm * 10) / 10},
                             {"along_body", std::round(l.along_body * 1000) / 1000},
                             {"location", l.label}});
  }
  surface.finish(attributes, point_attributes);

  std::vector<std::string> missing;  // the model's keypoints the map does not give
  const auto given = given_by_map(cm, st);
  for (int k = 0; k < cm.K(); ++k)
    if (!given[k]) missing.push_back(cm.keypoint_names[k]);
  json j;
  j["format"] = "ratbody-surface";
  j["version"] = 1;
  j["what"] = "body surface points predicted by ratbody predict from 3D keypoints; positions in mm, +z up";
  j["ratbody"] = {{"version", version()}, {"commit", commit()}};
  j["model"] = {{"file", st.model_path}, {"keypoints", cm.keypoint_names}, {"points", N}, {"surface_vertices", cm.surface.num_vertices()},
                {"ensemble", models.size() > 1 ? json(models.size()) : json(nullptr)}};
  j["keypoints"] = {{"file", attributes.at("source_file")},
                    {"format", kp.source_format},
                    {"map", st.map ? json(st.map_path) : json(nullptr)},
                    {"map_skeleton", st.map ? json(st.map->skeleton) : json(nullptr)},
                    {"model_keypoints_not_in_map", missing},
                    {"units", {{"read", kp.source_units}, {"how", units_how}, {"conversion", units_conversion(kp.source_units)}}},
                    {"up_axis", {{"read", kp.source_up}, {"how", up_how}, {"change", up_change}}},
                    {"smoothing", st.request.value("smooth_keypoints", "off")}};
  j["frames"] = {{"in_file", in_file},
                 {"range", st.frames ? json(st.frames->text()) : json(nullptr)},
                 {"count", frames.size()},
                 {"first", *lo},
                 {"last", *hi},
                 {"predicted", r.predicted},
                 {"without_enough_keypoints", r.skipped}};
  j["rat"] = {{"individual", st.rat},
              {"new_to_model", new_rat},
              {"size", size},
              {"size_from", new_rat ? "keypoint lengths, relative to the model's canonical rat" : "the model (a rat it was trained on)"}};
  j["outputs"] = {{"units", "mm"},
                  {"csv", "surface.csv"},
                  {"hdf5", "surface.h5"},
                  {"novelty", gate ? json("novelty.csv: each frame's pose novelty (see novelty)") : json(nullptr)},
                  {"points", "points/points_FRAME.ply (" + std::to_string(plys) + " files)"},
                  {"meshes", st.meshes ? json("meshes/mesh_FRAME.ply (" + std::to_string(meshes) + " files)") : json(nullptr)},
                  {"spread_mm", models.size() > 1 ? json("each point's spread over the ensemble's " + std::to_string(models.size()) +
                                                         " models, the RMS distance of their points from the mean (mm): surface.csv's "
                                                         "column spread_mm, surface.h5's dataset spread_mm [frames, points]")
                                                  : json(nullptr)}};
  if (st.meshes)
    j["meshes"] = {{"floor", {{"bound", floor_text(st.floor)},
                              {"margin_mm", st.floor.source == model::FloorBound::Source::none ? json(nullptr) : json(st.floor.margin_mm)},
                              {"meshes_through_it_before", sum.frames_through_floor},
                              {"vertices_through_it_before", sum.vertices_through_floor},
                              {"meshes_without_a_floor", sum.frames_without_floor}}},
                   {"surface_landmarks", seq.landmark_names.empty() ? json(nullptr) : json(landmark_text(*st.map))}};
  j["point_locations"] = {
      {"how", "on the model's canonical surface: side from the point's surface normal across the body axis (head - tail_base), "
              "dorsal or ventral within " + std::to_string(static_cast<int>(model::kDorsalVentralHalfAngleDeg)) +
              " degrees of the dorsal direction or its opposite, else lateral on the point's side of the sagittal plane; "
              "nearest_landmark the model's keypoint nearest to it, landmark_mm the straight-line distance at the canonical "
              "size; along_body the point's place along the axis, 0 at tail_base, 1 at the head; also surface.h5's "
              "point_names attributes location, side and nearest_landmark"},
      {"points", location_list}};
  if (gate) {
    j["novelty"] = {{"how", "each frame's pose novelty: the RMS distance (mm), over the keypoints both observe, of its keypoints in the "
                            "body frame (origin tail_base, x toward the nose along the floor, z up) from those of the nearest of the "
                            "model's training poses; a frame is novel beyond limit_mm, the 0.9 quantile of the novelty of the model's " +
                            gate->limit_from + " (docs/model.md)"},
                    {"limit_mm", gate->limit_mm},
                    {"training_poses", gate->novelty.reference_frames()},
                    {"novel_frames", sum.novel_frames},
                    {"frames_not_judged", sum.frames_not_judged},
                    {"gate", sum.novelty_gate_applied ? json("applied: on novel frames the ridge initial guess's points, faded in from 0.8 of the limit")
                                                      : json(nullptr)},
                    {"file", "novelty.csv"}};
    write_file_atomically((dir / "novelty.csv").string(), [&](std::ostream& os) {
      os << "frame,novelty_mm,novel\n";
      char line[64];
      for (const auto& [frame, d] : novelty) {
        if (std::isnan(d)) std::snprintf(line, sizeof line, "%d,,\n", frame);
        else std::snprintf(line, sizeof line, "%d,%.2f,%d\n", frame, double(d), double(d) > gate->limit_mm ? 1 : 0);
        os << line;
      }
    });
  }
  j["request"] = st.request;
  write_file_atomically((dir / "surface.json").string(), [&](std::ostream& os) { os << j.dump(2) << "\n"; });

  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("predict: %zu frames predicted (%.1f frames/s), %d without enough keypoints; %zu point clouds%s\n", r.predicted,
              double(r.frames) / std::max(r.seconds, 1e-9), r.skipped, plys,
              st.meshes ? (", " + std::to_string(meshes) + " meshes (" + std::to_string(cm.surface.num_vertices()) + " vertices, " +
                           std::to_string(cm.surface.num_faces()) + " faces each)").c_str()
                        : "");
  return r;
}

}  // namespace ratbody::cli
