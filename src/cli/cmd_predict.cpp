// ratbody predict: body surface points (and optionally whole surfaces) from a lab's 3D keypoint files, one
// session or many (--sessions, --shard), each written whole or not at all (cli/predict_outputs.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/predict_inputs.hpp"
#include "cli/predict_outputs.hpp"
#include "cli/predict_session.hpp"
#include "cli/smoothing_choice.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/shipped_model.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string absolute(const std::string& p) { return fs::absolute(p).lexically_normal().string(); }

// A folder that a run with other options made: the first request field that differs, "" when none does.
std::string differs(const fs::path& dir, const json& request) {
  json j;
  try {
    std::ifstream in(dir / "surface.json");
    j = json::parse(in).at("request");
  } catch (const std::exception&) {
    return "its surface.json cannot be read";
  }
  for (const auto& [key, value] : request.items())
    if (!j.contains(key) || j[key] != value)
      return key + " was " + (j.contains(key) ? j[key].dump() : std::string("not recorded")) + ", now " + value.dump();
  return "";
}

int run(const std::vector<std::string>& argv) {
  Args a("predict",
         "Predict body surface points from 3D keypoints (docs/input-formats.md) with a trained model: one keypoint file, or many "
         "sessions (--keypoints A,B,... or --sessions LIST), optionally one shard of them per job (--shard I/N).");
  a.option("model", "", "model file from `ratbody train` (default: the shipped pretrained model, assets/models/MODEL_CARD.md); "
                        "A,B,...: an ensemble, whose mean is the prediction and whose spread (RMS distance of the models from the "
                        "mean) is written as spread_mm")
      .option("keypoints", "", "keypoint file(s), comma-separated: Anipose CSV, DANNCE .mat, sleap-anipose .h5, DLC .csv/.h5, or a ratbody dataset")
      .option("sessions", "", "a text file listing keypoint files, one per line (# comments; relative to the list's folder); each is a session")
      .option("shard", "", "I/N: of the sessions (in list order), do those with index % N == I (for N jobs of a Slurm array, I = 0..N-1)")
      .option("format", "auto", "auto | ratbody | anipose | dannce | sleap | dlc")
      .option("map", "", "keypoint map (JSON, assets/maps/) naming which of the file's points is which keypoint")
      .option("units", "auto", "auto (check the file is in mm) | mm | cm | m (convert)")
      .option("up", "auto", "auto (check +z is up) | +z | -z | +y | -y | +x | -x (the file's up axis)")
      .option("frames", "", "A:B: only the frames numbered A to B-1 (as the file numbers them; ':B' and 'A:' too)")
      .option("min-score", "0", "points scored below this are missing")
      .option("track", "0", "sleap-anipose: which track")
      .option("session", "", "ratbody dataset: which session")
      .option("individual", "", "the rat: a ratbody dataset's individual, or a name for this rat (default: rat)")
      .option("out", "", "(required) output folder: surface.csv, surface.h5, surface.json, points/*.ply (and meshes/*.ply); "
                         "with several sessions, one folder per session inside it")
      .flag("overwrite", "replace the outputs a folder already holds (without it such a folder is refused, and complete sessions are skipped)")
      .flag("meshes", "also write a whole surface per frame (S̃'s faces, ARAP-fitted to the predicted points; the map's surface "
                      "landmarks, such as DANNCE's tail points, pull it too)")
      .option("floor", "paws", "with --meshes, the floor the surface may not go more than 2 mm through: paws (the lowest observed "
                               "paw of each frame) | none | a height Z in mm (+z up)")
      .option("new-rat-guises", "1", "1: a rat the model has not met has each point predicted with the C, T of the met rat that carries its bead, at its size; 0: every point with the met rats' mean");
  add_smoothing_option(a);
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;

  // Everything that can be checked before any work is.
  PredictSettings st;
  st.smoothing = smoothing_request(a, "predict");
  // Without --model, the model shipped in the library (its card says what it was trained on and how well it does).
  const bool shipped = !a.given("model");
  std::vector<std::string> model_files;  // as given
  if (!shipped) {
    std::stringstream list(a.str("model"));
    for (std::string f; std::getline(list, f, ',');) {
      if (f.empty()) throw BadInput("--model " + a.str("model") + ": an empty name in the list");
      model_files.push_back(f);
    }
    if (model_files.empty()) throw BadInput("--model: no model file given");
  }
  for (const auto& f : model_files) st.model_path += (st.model_path.empty() ? "" : ",") + absolute(f);
  if (shipped) st.model_path = "shipped:" + model::shipped_model_name();
  const std::string out = a.required("out");
  const long guises_flag = a.integer("new-rat-guises");
  if (guises_flag != 0 && guises_flag != 1) throw BadInput("predict: --new-rat-guises must be 0 or 1");
  st.guises = guises_flag == 1;
  st.meshes = a.on("meshes");
  st.floor = parse_floor(a.str("floor"), "predict");
  const bool overwrite = a.on("overwrite");
  if (a.given("frames")) st.frames = parse_frame_range(a.str("frames"));
  const Shard shard = a.given("shard") ? parse_shard(a.str("shard")) : Shard{};
  st.format = io::parse_keypoint_format(a.str("format"));
  st.read.units = io::parse_units(a.str("units"));
  st.read.up = io::parse_up_axis(a.str("up"));
  st.read.min_score = a.number("min-score");
  st.read.track = static_cast<int>(a.integer("track"));
  st.read.session = a.str("session");
  st.read.individual = a.str("individual");
  st.rat = st.read.individual.empty() ? "rat" : st.read.individual;
  if (a.given("map")) {
    st.map_path = absolute(a.str("map"));
    st.map = io::read_keypoint_map(a.str("map"));
  }
  for (const auto& f : model_files)
    if (!fs::is_regular_file(f)) throw BadInput("--model " + f + ": no such file");
  const std::vector<SessionInput> inputs = session_inputs(a.str("keypoints"), a.str("sessions"));
  const bool per_session = a.given("sessions") || inputs.size() > 1 || a.given("shard");
  st.request = {{"model", st.model_path},
                {"map", st.map_path},
                {"format", a.str("format")},
                {"units", a.str("units")},
                {"up", a.str("up")},
                {"frames", a.str("frames")},
                {"min_score", a.str("min-score")},
                {"track", a.str("track")},
                {"session", st.read.session},
                {"individual", st.rat},
                {"meshes", st.meshes},
                {"floor", a.str("floor")},
                {"new_rat_guises", guises_flag},
                {"smooth_keypoints", a.str("smooth-keypoints")},
                {"backend", a.str("backend")}};

  const OutputRoot root(out);
  struct Todo {
    const SessionInput* in;
    fs::path dir;
  };
  std::vector<Todo> todo;
  size_t mine = 0, complete = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (!shard.takes(i)) continue;
    ++mine;
    const fs::path dir = per_session ? root.path() / inputs[i].name : root.path();
    std::error_code ec;
    if (per_session && fs::exists(dir) && predict_outputs_in(dir).empty() && !fs::is_empty(dir, ec))
      throw BadInput(dir.string() + ": exists and is not a session's outputs: move it away");
    if (!overwrite) {
      if (per_session && predict_complete(dir)) {
        const std::string why = differs(dir, st.request);
        if (!why.empty())
          throw BadInput(dir.string() + " was predicted with other options (" + why +
                         "): pass --overwrite to predict it again, or choose another --out");
        ++complete;
        continue;
      }
      const std::string found = predict_outputs_in(dir);
      if (!found.empty())
        throw BadInput("--out " + dir.string() + ": already holds predict outputs (" + found + (predict_complete(dir) ? "" : "; incomplete") +
                       "): pass --overwrite to replace them, or choose another --out");
    }
    todo.push_back({&inputs[i], dir});
  }
  if (per_session)
    std::printf("predict: %zu session%s%s: %zu to predict, %zu already complete (skipped)\n", mine, mine == 1 ? "" : "s",
                a.given("shard") ? (" of " + std::to_string(inputs.size()) + " in shard " + a.str("shard")).c_str() : "", todo.size(),
                complete);
  if (todo.empty()) return kExitOk;

  auto be = backend_from(a, "predict");
  if (shipped)
    std::printf("predict: no --model: the shipped model %s (simulated rats; assets/models/MODEL_CARD.md says how well it does)\n",
                model::shipped_model_name().c_str());
  std::vector<std::unique_ptr<model::RatBodyFormer>> members;
  if (shipped) members.push_back(model::load_shipped_model(*be));
  for (const auto& f : model_files) {
    members.push_back(model::load_checkpoint(f, *be));
    const auto& first = members.front()->canonical(), &c = members.back()->canonical();
    if (c.keypoint_names != first.keypoint_names)
      throw BadInput("--model " + f + ": its keypoints differ from those of " + model_files.front() + " (an ensemble's models share keypoints and points)");
    if (c.point_names != first.point_names)
      throw BadInput("--model " + f + ": its points differ from those of " + model_files.front() + " (an ensemble's models share keypoints and points)");
  }
  std::vector<model::RatBodyFormer*> models;
  for (auto& m : members) models.push_back(m.get());
  check_map_gives_model_keypoints(models.front()->canonical(), st);
  for (const Todo& t : todo) {
    SessionStage stage(t.dir, !per_session);
    predict_session(models, st, *t.in, stage.dir());
    stage.commit(overwrite);
    std::printf("predict: wrote %s\n", t.dir.string().c_str());
  }
  return kExitOk;
}

const CommandRegistration registration("predict", {"predict body surface points from a lab's 3D keypoint file(s)", run});

}  // namespace
}  // namespace ratbody::cli
