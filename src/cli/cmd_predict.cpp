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
#include "cli/model_options.hpp"
#include "cli/predict_inputs.hpp"
#include "cli/predict_options.hpp"
#include "cli/predict_outputs.hpp"
#include "cli/predict_session.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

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
  add_model_option(a);
  a.option("keypoints", "", "keypoint file(s), comma-separated: Anipose CSV, DANNCE .mat, sleap-anipose .h5, DLC .csv/.h5, or a ratbody dataset "
                            "(this or --sessions required)")
      .option("sessions", "", "a text file listing keypoint files, one per line (# comments; relative to the list's folder); each is a session")
      .option("shard", "", "I/N: of the sessions (in list order), do those with index % N == I (for N jobs of a Slurm array, I = 0..N-1)");
  add_keypoint_reading_options(a);
  a.required_option("out", "output folder (created): surface.csv, surface.h5, surface.json, novelty.csv, points/*.ply (and meshes/*.ply); "
                           "with several sessions, one folder per session inside it")
      .flag("overwrite", "replace the outputs a folder already holds (without it such a folder is refused, and complete sessions are skipped)")
      .flag("meshes", "also write a whole surface per frame (S̃'s faces, ARAP-fitted to the predicted points; the map's surface "
                      "landmarks, such as DANNCE's tail points, pull it too)");
  add_prediction_options(a);
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;

  // Everything that can be checked before any work is.
  backend_name(a);
  const ModelChoice models = model_choice(a);
  const PredictSettings st = predict_settings_from(a, models, a.on("meshes"));
  check_model_files(models);
  const std::string out = a.str("out");
  const bool overwrite = a.on("overwrite");
  const Shard shard = a.given("shard") ? parse_shard(a.str("shard")) : Shard{};
  const std::vector<SessionInput> inputs = session_inputs(a.str("keypoints"), a.str("sessions"));
  const bool per_session = a.given("sessions") || inputs.size() > 1 || a.given("shard");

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

  auto be = backend_from(a);
  std::vector<std::unique_ptr<model::RatBodyFormer>> members = load_models(models, *be, "predict");
  std::vector<model::RatBodyFormer*> models_run;
  for (auto& m : members) models_run.push_back(m.get());
  check_map_gives_model_keypoints(models_run.front()->canonical(), st);
  for (const Todo& t : todo) {
    SessionStage stage(t.dir, !per_session);
    predict_session(models_run, st, *t.in, stage.dir());
    stage.commit(overwrite);
    std::printf("predict: wrote %s\n", t.dir.string().c_str());
  }
  return kExitOk;
}

const CommandRegistration registration("predict", {"predict body surface points from a lab's 3D keypoint file(s)", run});

}  // namespace
}  // namespace ratbody::cli
