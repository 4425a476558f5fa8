// What `ratbody overlay` and `ratbody view` draw: a folder that `ratbody predict --meshes` wrote (surface.json,
// meshes/mesh_FRAME.ply), its keypoints read again as predict read them, and the way back from ratbody's frame
// (mm, +z up) to the keypoint file's own axes and units, which are the calibration's (Anipose triangulates the
// keypoints with that calibration).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "ratbody/geom/mesh.hpp"
#include "ratbody/io/keypoints.hpp"

namespace ratbody::cli {

struct SurfacesFolder {
  std::filesystem::path dir;
  nlohmann::json info;                            // surface.json
  std::map<int, std::filesystem::path> meshes;    // frame number -> its mesh (frames predict could not do have none)
  long frames_in_file = 0;                        // frames of the keypoint file (a video of it has as many)
  std::string up_read = "+z", units_read = "mm";  // the file's up axis and units, as predict read them
  Eigen::MatrixXi faces;                          // the meshes' faces (every mesh has the same)

  // Frame `frame`'s mesh vertices (n×3, ratbody's frame); BadInput naming the file when its faces differ.
  Eigen::MatrixXd vertices(int frame) const;
};

// BadInput naming `option` and `dir` when it is not predict's complete output or was made without --meshes.
SurfacesFolder read_surfaces_folder(const std::string& dir, const std::string& option = "--surfaces");

// The keypoint file surface.json names, read with the options predict used (map, format, units, up, score, track,
// session, individual). BadInput naming the file when it is gone (pass --keypoints then).
io::KeypointTrack recorded_keypoints(const SurfacesFolder& s);

// Rows of V (ratbody's frame: mm, +z up) in the keypoint file's own axes and units: predict's up rotation and
// unit conversion undone. up: "+z", "-z", "+y", "-y", "+x", "-x"; units: "mm", "cm", "m".
Eigen::MatrixXd to_file_frame(const Eigen::MatrixXd& V, const std::string& up, const std::string& units);

}  // namespace ratbody::cli
