// Staging and committing predict's outputs (src/cli/predict_outputs.hpp).
#include "cli/predict_outputs.hpp"

#include "cli/args.hpp"

namespace ratbody::cli {
namespace fs = std::filesystem;

std::string predict_outputs_in(const fs::path& dir) {
  std::string found;
  std::error_code ec;
  for (const char* name : kPredictOutputs)
    if (fs::exists(dir / name, ec)) found += (found.empty() ? "" : ", ") + std::string(name);
  return found;
}

bool predict_complete(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "surface.json", ec);
}

OutputRoot::OutputRoot(const std::string& out) : path_(out) {
  if (out.empty()) throw BadInput("--out is required");
  std::error_code ec;
  if (fs::exists(path_, ec)) {
    if (!fs::is_directory(path_, ec)) throw BadInput("--out " + out + ": exists and is not a folder");
  } else {
    made_ = fs::create_directories(path_, ec);
    if (ec || !fs::is_directory(path_)) throw BadInput("--out " + out + ": cannot be made (" + ec.message() + ")");
  }
  // Writable: the staging folders are made inside it.
  const fs::path probe = path_ / ".predict.probe";
  fs::create_directory(probe, ec);
  if (ec) {
    if (made_) fs::remove(path_, ec);
    throw BadInput("--out " + out + ": cannot write in it (" + ec.message() + ")");
  }
  fs::remove(probe, ec);
}

OutputRoot::~OutputRoot() {
  std::error_code ec;
  if (made_ && fs::is_empty(path_, ec)) fs::remove(path_, ec);
}

SessionStage::SessionStage(const fs::path& final_dir, bool in_place)
    : final_(final_dir),
      stage_(in_place ? final_dir / ".predict.partial" : final_dir.parent_path() / (final_dir.filename().string() + ".partial")),
      in_place_(in_place) {
  fs::remove_all(stage_);  // what a killed run left
  fs::create_directories(stage_);
}

SessionStage::~SessionStage() {
  std::error_code ec;
  if (!committed_) fs::remove_all(stage_, ec);
}

void SessionStage::commit(bool replace) {
  if (in_place_) {
    // --out is the user's folder: only predict's own names are replaced, surface.json last.
    if (replace)
      for (const char* name : kPredictOutputs) fs::remove_all(final_ / name);
    for (auto it = std::rbegin(kPredictOutputs); it != std::rend(kPredictOutputs); ++it)
      if (fs::exists(stage_ / *it)) fs::rename(stage_ / *it, final_ / *it);
    fs::remove_all(stage_);
  } else {
    // The session's folder is predict's alone: one rename makes it appear whole. An old one is moved aside
    // first (a folder that holds files cannot be renamed over) and removed after.
    const fs::path old = final_.parent_path() / (final_.filename().string() + ".old");
    fs::remove_all(old);
    if (fs::exists(final_)) {
      if (!replace) throw BadInput(final_.string() + ": exists (pass --overwrite to replace it)");
      fs::rename(final_, old);
    }
    fs::rename(stage_, final_);
    fs::remove_all(old);
  }
  committed_ = true;
}

}  // namespace ratbody::cli
