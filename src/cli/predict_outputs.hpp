// Where `ratbody predict` writes, and how it never leaves something that looks complete and is not.
//
// A session's outputs (surface.csv, surface.h5, novelty.csv, points/, meshes/, surface.json) are made in a staging folder and
// moved into place only when all are written; surface.json, which says what they are, comes last, so a folder
// with surface.json is complete. One session: --out holds them, staged in --out/.predict.partial. Several
// sessions (or --shard): --out/<session>/ each, staged in --out/<session>.partial and renamed when complete.
// A killed job leaves only a *.partial folder, which the next run removes and redoes.
#pragma once
#include <filesystem>
#include <string>

namespace ratbody::cli {

// The names predict writes into a session's folder, surface.json first.
inline constexpr const char* kPredictOutputs[] = {"surface.json", "surface.csv", "surface.h5", "novelty.csv", "points", "meshes"};

// Any of kPredictOutputs in `dir`: the names found, comma-separated ("" when none).
std::string predict_outputs_in(const std::filesystem::path& dir);
// `dir` holds surface.json: its outputs are complete.
bool predict_complete(const std::filesystem::path& dir);

// --out, made before any work: BadInput naming it when it cannot be made or is not a folder. If this run made
// it and leaves it empty (a bad input later), it is removed again.
class OutputRoot {
 public:
  explicit OutputRoot(const std::string& out);
  ~OutputRoot();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  bool made_ = false;
};

// One session's outputs being made: `dir()` is the staging folder (made empty: a stale one from a killed run
// is removed); commit() moves them into `final_dir`, replacing the outputs a folder held (only with
// replace = true: the caller has checked --overwrite). Destroyed before commit(), the staging folder is removed.
class SessionStage {
 public:
  // in_place: the session's folder is --out itself (one session), which may hold other files of the user's.
  SessionStage(const std::filesystem::path& final_dir, bool in_place);
  ~SessionStage();
  SessionStage(const SessionStage&) = delete;
  SessionStage& operator=(const SessionStage&) = delete;

  const std::filesystem::path& dir() const { return stage_; }
  void commit(bool replace);

 private:
  std::filesystem::path final_, stage_;
  bool in_place_, committed_ = false;
};

}  // namespace ratbody::cli
