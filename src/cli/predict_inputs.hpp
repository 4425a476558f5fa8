// What `ratbody predict` is asked to read: the sessions (one keypoint file, several, or a list file), which of
// them this job does (--shard I/N), and which frames (--frames A:B). Every problem is a BadInput naming the
// option, the file or the line, found before any work.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "ratbody/model/dense_surface.hpp"

namespace ratbody::cli {

struct SessionInput {
  std::string path;  // as given (a list file's relative paths are taken from the list's folder)
  std::string name;  // the session's outputs' folder name under --out
};

// `keypoints`: one path or several separated by commas; `list_file`: a text file with one path per line (blank
// lines and lines starting with '#' skipped; relative paths are relative to the list's folder); either may be
// empty, not both. Every path must exist. A list line "NAME<tab>PATH" names its session (workflows/Snakefile
// names each by its folder); otherwise a session's name is its file name without the extension (a
// directory: its name), and where two such sessions would share a name, each of those is named by its path from
// their common folder, '/' written '_', so every name is unique and the same in every shard of the list.
std::vector<SessionInput> session_inputs(const std::string& keypoints, const std::string& list_file);

struct Shard {
  long index = 0, count = 1;  // this job takes the sessions i (0-based, list order) with i % count == index
  bool takes(size_t i) const { return static_cast<long>(i % static_cast<size_t>(count)) == index; }
};
// "I/N" with 0 <= I < N; BadInput naming --shard otherwise.
Shard parse_shard(const std::string& text);

// --frames A:B: the frames numbered A to B - 1 as the file numbers them (the outputs' frame column); A or B may
// be left out (":500", "1000:").
struct FrameRange {
  std::optional<long> first, end;
  bool contains(long frame) const { return (!first || frame >= *first) && (!end || frame < *end); }
  std::string text() const;  // "A:B", "A:", ":B"
};
FrameRange parse_frame_range(const std::string& text);

// --floor of predict and overlay: paws (the lowest observed paw of each frame) | none | a height in mm (+z up);
// anything else is BadInput naming the command.
model::FloorBound parse_floor(const std::string& text, const std::string& command);

}  // namespace ratbody::cli
