// The sessions, the shard and the frame range of `ratbody predict` (src/cli/predict_inputs.hpp).
#include "cli/predict_inputs.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "cli/args.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

bool parse_long(const std::string& s, long& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// The file name without its extension; a directory (a ratbody dataset) by its own name.
std::string stem_of(const fs::path& p) {
  const fs::path q = p.has_filename() ? p : p.parent_path();
  return fs::is_directory(q) ? q.filename().string() : q.stem().string();
}

// Where two sessions share a stem: their paths from the common folder of all such sessions.
std::string name_from(const fs::path& p, const fs::path& common) {
  fs::path rel = fs::path(fs::weakly_canonical(p)).lexically_relative(common);
  if (!fs::is_directory(p)) rel.replace_extension();
  std::string s = rel.generic_string();
  for (char& c : s)
    if (c == '/') c = '_';
  return s;
}

fs::path common_folder(const std::vector<fs::path>& paths) {
  fs::path common = fs::weakly_canonical(paths.front()).parent_path();
  for (const auto& p : paths) {
    const fs::path q = fs::weakly_canonical(p).parent_path();
    fs::path c;
    for (auto a = common.begin(), b = q.begin(); a != common.end() && b != q.end() && *a == *b; ++a, ++b) c /= *a;
    common = c;
  }
  return common;
}

}  // namespace

std::vector<SessionInput> session_inputs(const std::string& keypoints, const std::string& list_file) {
  struct Given {
    std::string path, where;  // where: the option or the list's line (for messages)
    std::string name;         // a list line's own name for the session ("" when it gives none)
  };
  std::vector<Given> given;
  if (!keypoints.empty()) {
    size_t start = 0;
    while (true) {
      const size_t comma = keypoints.find(',', start);
      const std::string p = trim(keypoints.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (p.empty()) throw BadInput("--keypoints '" + keypoints + "': an empty path in the list");
      given.push_back({p, "--keypoints", ""});
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (!list_file.empty()) {
    std::ifstream in(list_file);
    if (!in) throw BadInput("--sessions " + list_file + ": cannot be read");
    const fs::path base = fs::path(list_file).parent_path();
    size_t line_no = 0;
    for (std::string line; std::getline(in, line);) {
      ++line_no;
      std::string p = trim(line);
      if (p.empty() || p[0] == '#') continue;
      const std::string where = list_file + ":" + std::to_string(line_no);
      std::string name;  // "NAME<TAB>PATH": the session's name is given
      if (const auto tab = p.find('\t'); tab != std::string::npos) {
        name = trim(p.substr(0, tab)), p = trim(p.substr(tab + 1));
        if (name.empty() || p.empty()) throw BadInput(where + ": expected PATH or NAME<tab>PATH");
        if (name.find('/') != std::string::npos) throw BadInput(where + ": the session name '" + name + "' holds a '/'");
      }
      given.push_back({fs::path(p).is_absolute() ? p : (base / p).string(), where, name});
    }
    if (given.empty()) throw BadInput("--sessions " + list_file + ": lists no keypoint file");
  }
  if (given.empty()) throw BadInput("--keypoints or --sessions is required");
  std::vector<SessionInput> out;
  std::set<std::string> seen;
  for (const auto& g : given) {
    std::error_code ec;
    if (!fs::exists(g.path, ec)) throw BadInput(g.where + ": " + g.path + ": no such file or directory");
    if (!seen.insert(fs::weakly_canonical(g.path).string()).second) throw BadInput(g.where + ": " + g.path + " is listed twice");
    out.push_back({g.path, g.name.empty() ? stem_of(g.path) : g.name});
  }
  // Shared stems: named by their paths from their common folder instead (a name the list gives stays).
  std::map<std::string, std::vector<size_t>> by_stem;
  for (size_t i = 0; i < out.size(); ++i)
    if (given[i].name.empty()) by_stem[out[i].name].push_back(i);
  for (const auto& [stem, ids] : by_stem) {
    if (ids.size() < 2) continue;
    std::vector<fs::path> paths;
    for (size_t i : ids) paths.push_back(out[i].path);
    const fs::path common = common_folder(paths);
    for (size_t i : ids) out[i].name = name_from(out[i].path, common);
  }
  std::map<std::string, std::string> owner;
  for (const auto& s : out) {
    if (s.name.empty() || s.name[0] == '.' || s.name.ends_with(".partial") || s.name.ends_with(".old"))
      throw BadInput(s.path + ": makes the session name '" + s.name + "', which predict cannot use as a folder name");
    const auto [it, fresh] = owner.emplace(s.name, s.path);
    if (!fresh) throw BadInput(s.path + " and " + it->second + " both make the session name '" + s.name + "': rename one");
  }
  return out;
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  if (slash == std::string::npos || !parse_long(text.substr(0, slash), s.index) || !parse_long(text.substr(slash + 1), s.count))
    throw BadInput("--shard '" + text + "': expected I/N (this job's index I and the number of jobs N, 0 <= I < N)");
  if (s.count < 1) throw BadInput("--shard " + text + ": N must be at least 1");
  if (s.index < 0 || s.index >= s.count)
    throw BadInput("--shard " + text + ": I must be in 0.." + std::to_string(s.count - 1) + " (jobs are numbered from 0)");
  return s;
}

std::string FrameRange::text() const {
  return (first ? std::to_string(*first) : "") + ":" + (end ? std::to_string(*end) : "");
}

model::FloorBound parse_floor(const std::string& text, const std::string& command) {
  model::FloorBound f;
  if (text == "paws") {
    f.source = model::FloorBound::Source::lowest_paw;
  } else if (text == "none") {
    f.source = model::FloorBound::Source::none;
  } else {
    size_t used = 0;
    try {
      f.z_mm = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || !std::isfinite(f.z_mm) || std::abs(f.z_mm) > 1e7)
      throw BadInput(command + ": --floor must be paws, none or a height in mm (+z up), got '" + text + "'");
    f.source = model::FloorBound::Source::stated;
  }
  return f;
}

FrameRange parse_frame_range(const std::string& text) {
  const auto colon = text.find(':');
  const std::string how = "--frames '" + text + "': expected A:B, the frames numbered A to B-1 (A or B may be left out: ':500', '1000:')";
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) throw BadInput(how);
  FrameRange r;
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  long v;
  if (!a.empty()) {
    if (!parse_long(a, v) || v < 0) throw BadInput(how);
    r.first = v;
  }
  if (!b.empty()) {
    if (!parse_long(b, v) || v < 0) throw BadInput(how);
    r.end = v;
  }
  if (!r.first && !r.end) throw BadInput(how);
  if (r.first && r.end && *r.first >= *r.end) throw BadInput("--frames " + text + ": A must be below B (the range holds A to B-1)");
  return r;
}

}  // namespace ratbody::cli
