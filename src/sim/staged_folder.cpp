#include "sim/staged_folder.hpp"

#include <filesystem>

#include "ratbody/error.hpp"

namespace ratbody::sim {
namespace fs = std::filesystem;

namespace {
std::string without_trailing_slash(const std::string& out) {  // "data/" stages in "data.partial", not inside data
  fs::path p(out);
  while (!p.empty() && !p.has_filename() && p != p.root_path()) p = p.parent_path();
  return p.string();
}
}  // namespace

StagedFolder::StagedFolder(std::string out) : out_(without_trailing_slash(out)), stage_(out_ + ".partial") {
  std::error_code ec;
  fs::remove_all(stage_, ec);
  if (ec) throw InputError(stage_ + ": cannot remove the folder a stopped run left: " + ec.message());
  fs::create_directories(stage_, ec);
  if (ec || !fs::is_directory(stage_))
    throw InputError(stage_ + ": cannot create the dataset folder" + (ec ? ": " + ec.message() : std::string()));
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(stage_, ec);
}

void StagedFolder::commit() {
  std::error_code ec;
  auto fail = [&](const std::string& what) { throw InputError(out_ + ": " + what + ": " + ec.message()); };
  if (!fs::exists(out_) || (fs::is_directory(out_) && fs::is_empty(out_))) {
    fs::remove(out_, ec);
    if (ec) fail("cannot replace the empty folder");
    fs::rename(stage_, out_, ec);
    if (ec) fail("cannot rename " + stage_ + " onto it");
    committed_ = true;
    return;
  }
  if (!fs::is_directory(out_)) {
    ec = std::make_error_code(std::errc::not_a_directory);
    fail("cannot write the dataset there");
  }
  const fs::path out(out_), stage(stage_);
  fs::remove(out / "dataset.json", ec);
  if (ec) fail("cannot remove the old dataset.json");
  for (const auto& e : fs::directory_iterator(stage)) {
    const fs::path name = e.path().filename();
    if (name == "dataset.json") continue;
    fs::remove_all(out / name, ec);
    if (ec) fail("cannot replace " + (out / name).string());
    fs::rename(e.path(), out / name, ec);
    if (ec) fail("cannot move " + e.path().string() + " into it");
  }
  if (fs::exists(stage / "dataset.json")) {
    fs::rename(stage / "dataset.json", out / "dataset.json", ec);
    if (ec) fail("cannot move " + (stage / "dataset.json").string() + " into it");
  }
  committed_ = true;
  fs::remove_all(stage, ec);
}

}  // namespace ratbody::sim
