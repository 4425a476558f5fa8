// Writing predicted body surfaces in files users load anywhere, and reading ratbody's own back
// (docs/input-formats.md, "Outputs"). Every file is written to `PATH.tmp` and renamed, so a file is there
// whole or not at all; on failure the temporary file is removed and an existing file at PATH is untouched.
//
//   CSV   frame,point,x,y,z      one row per valid point, shortest decimal that reads back to the same float
//         (frame,point,x,y,z,spread_mm with a spread: an ensemble's prediction)
//   HDF5  points  float32 [F, N, 3] (attribute units = "mm"), point_names string [N], frames int32 [F],
//         valid uint8 [F, N] (only when some point is invalid), spread_mm float32 [F, N] (only with a spread;
//         attribute units = "mm"); the track's `attributes` as string attributes
//         of the file's root group (what the surface is: model, map, source file, ... — see ratbody predict);
//         its `point_attributes` as string-array attributes [N] of point_names (what each point is, e.g.
//         location = "dorsal, near tail_base (12 mm)")
//   PLY   one file per frame, DIR/PREFIX_FRAME.ply (FRAME zero-padded to 6 digits): a point cloud of the valid
//         points, or a mesh of all N points on the given faces (faces with an invalid corner are left out)
//
//   io::SurfaceTrack s{names, kp.frames, xyz /* F×N×3 mm */, {}};
//   io::write_surface_csv(out + "/surface.csv", s);
//   io::write_surface_h5(out + "/surface.h5", s);
//   io::write_surface_ply_meshes(out + "/mesh", "surface", s, faces /* 3 per triangle */);
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace ratbody::io {

struct SurfaceTrack {
  std::vector<std::string> point_names;  // N distinct names (no commas, quotes or line breaks)
  std::vector<int> frames;               // F frame numbers, distinct, >= 0
  std::vector<float> xyz;                // F × N × 3, mm; valid points finite
  std::vector<uint8_t> valid;            // F × N (1 = valid), or empty: all valid
  // F × N, mm, or empty: each point's spread, an ensemble's RMS distance of its members from their mean (finite
  // and >= 0 where the point is valid).
  std::vector<float> spread_mm;
  // What the surface is (HDF5 root attributes; the CSV and PLY files have none): distinct non-empty names,
  // written and read back in name order.
  std::map<std::string, std::string> attributes;
  // What each point is (HDF5 attributes of the dataset point_names, one string per point in its order; the
  // CSV and PLY files have none): distinct non-empty names, each N values.
  std::map<std::string, std::vector<std::string>> point_attributes;

  size_t num_frames() const { return frames.size(); }
  size_t num_points() const { return point_names.size(); }
  bool is_valid(size_t f, size_t j) const { return valid.empty() || valid[f * point_names.size() + j] != 0; }
};

// Throws InputError (naming `what`, e.g. the output path) when sizes, names, frames or values are inconsistent.
void check_surface(const SurfaceTrack& s, const std::string& what);

void write_surface_csv(const std::string& path, const SurfaceTrack& s);
// Reads a file write_surface_csv wrote. Points are ordered as `point_names` when given (a name not in it is
// an error), else by first appearance. Frames are in file order; a point absent from a frame is invalid
// (xyz NaN), and `valid` is left empty when every point of every frame is present.
SurfaceTrack read_surface_csv(const std::string& path, const std::vector<std::string>& point_names = {});

void write_surface_h5(const std::string& path, const SurfaceTrack& s);
// Reads the root group's string attributes into `attributes` (a file without any has none).
SurfaceTrack read_surface_h5(const std::string& path);

// One PLY per frame in `dir` (created if missing); returns the paths written, in frame order. If a frame
// fails, the files this call wrote are removed again.
std::vector<std::string> write_surface_ply_points(const std::string& dir, const std::string& prefix,
                                                  const SurfaceTrack& s);
// `faces`: 3 × nf point indices (triangles). Every point must be finite (the mesh keeps all N vertices so a
// vertex index is a point index); faces with an invalid corner are dropped.
std::vector<std::string> write_surface_ply_meshes(const std::string& dir, const std::string& prefix,
                                                  const SurfaceTrack& s, const std::vector<int>& faces);
// DIR/PREFIX_000042.ply
std::string surface_ply_path(const std::string& dir, const std::string& prefix, int frame);

// A session's surface.csv and surface.h5 written a chunk of frames at a time, so that `ratbody predict` never
// holds a session's points whole (docs/reliability.md, large inputs). The CSV's bytes are write_surface_csv's for
// the same track; the HDF5 file holds write_surface_h5's datasets and attributes (points, frames and spread_mm
// made at their full size when opened and filled chunk by chunk; valid, when a frame was not predicted, at
// finish). Both are written under temporaries (temporary_path) and renamed onto their names by finish();
// destroyed before it, the temporaries are removed. InputError naming the path on any failure.
class SurfaceStreamWriter {
 public:
  // `frames`: every frame of the session, in order; `spread`: an ensemble's spread_mm is written too.
  SurfaceStreamWriter(const std::string& csv_path, const std::string& h5_path, std::vector<std::string> point_names,
                      std::vector<int> frames, bool spread);
  ~SurfaceStreamWriter();
  SurfaceStreamWriter(const SurfaceStreamWriter&) = delete;
  SurfaceStreamWriter& operator=(const SurfaceStreamWriter&) = delete;
  // The session's frames [first, first + count), in order, each once: xyz count × N × 3, spread count × N (empty
  // without spread), predicted per frame (a frame not predicted has no valid point; its xyz are written as given).
  void add(size_t first, size_t count, const std::vector<float>& xyz, const std::vector<float>& spread,
           const std::vector<uint8_t>& predicted);
  // After every frame was added: the root attributes (and point_names' attributes, each N strings: see
  // SurfaceTrack::point_attributes) are written and both files renamed into place.
  void finish(const std::map<std::string, std::string>& attributes,
              const std::map<std::string, std::vector<std::string>>& point_attributes = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratbody::io
