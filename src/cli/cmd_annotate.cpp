// ratbody annotate: semi-automatic annotation (docs/annotation.md). A model trained on the manual labels
// predicts the unlabelled frames of a split's train_semi_auto ranges; each frame's anonymous beads are matched
// to the predictions (Hungarian method, gated, ambiguous matches left out) and labelled semi_auto. The output
// is a complete dataset folder: DIR's files as they are, markers.csv with the new labels, masks/, images/ and
// depth/ as links to DIR's, so `ratbody train --data OUT` and `ratbody eval --data OUT` read it unchanged.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/dataset_options.hpp"
#include "ratbody/atomic_file.hpp"
#include "ratbody/capture/semi_auto.hpp"
#include "ratbody/model/checkpoint.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw BadInput(p.string() + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// markers.csv of `out` from DIR's text: only the changed rows are rewritten (their marker and label fields),
// every other byte stays as the lab wrote it (numbers keep their digits).
std::string relabelled_markers(const fs::path& csv, const data::Dataset& in, const data::Dataset& out) {
  const std::string text = slurp(csv);
  std::vector<std::string> lines;
  for (size_t a = 0; a < text.size();) {
    size_t b = text.find('\n', a);
    if (b == std::string::npos) b = text.size();
    lines.push_back(text.substr(a, b - a));
    a = b + 1;
  }
  if (lines.size() != in.markers.size() + 1)
    throw std::runtime_error(csv.string() + ": " + std::to_string(lines.size()) + " lines for " + std::to_string(in.markers.size()) +
                             " rows");
  std::string s = lines[0] + "\n";
  for (size_t r = 0; r < in.markers.size(); ++r) {
    const auto& a = in.markers[r];
    const auto& b = out.markers[r];
    std::string& line = lines[r + 1];
    if (a.label != b.label || a.marker != b.marker) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
      if (!line.empty() && line.back() == ',') f.push_back("");
      if (f.size() != 8) throw std::runtime_error(csv.string() + ":" + std::to_string(r + 2) + ": not 8 fields");
      f[3] = b.marker, f[7] = b.label;
      line = f[0];
      for (size_t k = 1; k < f.size(); ++k) line += "," + f[k];
    }
    s += line + "\n";
  }
  return s;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw BadInput(p.string() + ": cannot write");
}

// The folder a run makes beside OUT before renaming it onto OUT: .OUT.tmp-PID.
fs::path staging_folder(const fs::path& out, long pid) {
  return fs::absolute(out).parent_path() / ("." + out.filename().string() + ".tmp-" + std::to_string(pid));
}

// Removes the staging folders of killed runs (their process gone: a SIGKILL left the folder half made); a live
// process's (another annotate writing the same OUT) stays.
void remove_stale_staging_folders(const fs::path& out) {
  const std::string stem = "." + out.filename().string() + ".tmp-";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::absolute(out).parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= stem.size() || name.compare(0, stem.size(), stem) != 0) continue;
    const std::string pid = name.substr(stem.size());
    if (pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (!process_is_gone(std::stol(pid))) continue;
    std::error_code rm;
    fs::remove_all(e.path(), rm);
  }
}

int run(const std::vector<std::string>& argv) {
  Args a("annotate",
         "Semi-automatic annotation: label the unlabelled beads of a split's train_semi_auto frames with a trained model "
         "(Hungarian matching to its predictions) and write the dataset with them as a new folder (docs/annotation.md).");
  a.required_option("model", "model file from `ratbody train` (trained on the manual labels)");
  add_dataset_options(a, "split name in splits.json; its train_semi_auto frames are annotated");
  a.required_option("out", "output folder, created (must not exist, or be empty): the dataset with the new labels")
      .option("gate", "8", "mm: a bead is never given a marker predicted farther than this")
      .option("margin", "2", "mm: leave a match out when another labelling of the frame is worse by less than this (0: keep all)");
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  backend_name(a);
  const std::string model_path = a.str("model"), dir = a.str("data"), split = a.str("split");
  const fs::path out = a.str("out");
  capture::SemiAutoOptions o;
  o.gate_mm = a.number_in("gate", 0, 1e6, Ends::open_high);
  o.margin_mm = a.number_in("margin", 0, 1e6, Ends::open_high);
  if (fs::exists(out) && !(fs::is_directory(out) && fs::is_empty(out)))
    throw BadInput("annotate: --out " + out.string() + " exists and is not an empty directory");

  remove_stale_staging_folders(out);

  auto be = backend_from(a);
  auto m = model::load_checkpoint(model_path, *be);
  const data::Dataset d = data::read_dataset(dir);
  if (split_named(d, a).train_semi_auto.empty())
    throw BadInput(dir + "/splits.json: split '" + split + "' has no train_semi_auto ranges");
  if (d.keypoint_names != m->canonical().keypoint_names)
    throw BadInput(dir + "/dataset.json: keypoints differ from the model's (" + model_path + ")");
  capture::SemiAutoReport r;
  const data::Dataset labelled = capture::annotate_semi_auto(*m, d, split, o, &r);

  // The new folder is made under a temporary name beside OUT and renamed when complete.
  const fs::path src = fs::absolute(dir);
  const fs::path tmp = staging_folder(out, ::getpid());
  try {
    fs::create_directories(tmp);
    for (const char* f : {"dataset.json", "individuals.csv", "keypoints.csv", "splits.json", "calibration.toml", "canonical.ply",
                          "truth_markers.csv"})
      if (fs::exists(src / f)) fs::copy_file(src / f, tmp / f);
    write_text(tmp / "markers.csv", relabelled_markers(src / "markers.csv", d, labelled));
    for (const char* f : {"masks", "images", "depth"})
      if (fs::is_directory(src / f)) fs::create_directory_symlink(fs::canonical(src / f), tmp / f);
    (void)data::read_dataset(tmp.string());  // what train and eval will read: it must read back
    if (fs::exists(out)) fs::remove(out);  // empty (checked above)
    fs::rename(tmp, out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  const long left = r.beads - r.labelled;
  std::printf("annotate: %s split %s: %d frames with unlabelled beads predicted (%d without enough keypoints, %d of rats "
              "the model has no markers of)\n",
              dir.c_str(), split.c_str(), r.frames, r.frames_unpredicted, r.frames_unknown_rat);
  std::printf("annotate: %ld beads labelled semi_auto (%.1f %%, mean %.2f mm from the prediction), %ld left unlabelled "
              "(%ld beyond the %.1f mm gate, %ld ambiguous: margin < %.1f mm); %ld unlabelled rows elsewhere untouched\n",
              r.labelled, r.beads ? 100.0 * double(r.labelled) / double(r.beads) : 0.0, r.mean_match_mm, left, r.beyond_gate,
              o.gate_mm, r.ambiguous, o.margin_mm, r.left_elsewhere);
  std::printf("annotate: wrote %s\n", out.string().c_str());
  return kExitOk;
}

const CommandRegistration registration("annotate", {"label unlabelled beads from a model's predictions (semi-automatic annotation)", run});

}  // namespace
}  // namespace ratbody::cli
