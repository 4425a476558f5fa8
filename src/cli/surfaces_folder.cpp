// Reading predict's output folder for overlay and view (src/cli/surfaces_folder.hpp).
#include "cli/surfaces_folder.hpp"

#include <fstream>
#include <regex>

#include "cli/args.hpp"
#include "ratbody/geom/mesh_io.hpp"

namespace ratbody::cli {
namespace fs = std::filesystem;
using nlohmann::json;

SurfacesFolder read_surfaces_folder(const std::string& dir, const std::string& option) {
  SurfacesFolder s;
  s.dir = dir;
  const std::string what = option + " " + dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw BadInput(what + ": no such folder");
  if (!fs::is_regular_file(s.dir / "surface.json", ec))
    throw BadInput(what + ": has no surface.json (not the complete output of ratbody predict)");
  try {
    std::ifstream in(s.dir / "surface.json");
    s.info = json::parse(in);
    s.frames_in_file = s.info.at("frames").at("in_file").get<long>();
    s.up_read = s.info.at("keypoints").at("up_axis").at("read").get<std::string>();
    s.units_read = s.info.at("keypoints").at("units").at("read").get<std::string>();
  } catch (const std::exception& e) {
    throw BadInput(what + "/surface.json: cannot be read (" + std::string(e.what()) + ")");
  }
  if (s.info.at("outputs").value("meshes", json()).is_null())
    throw BadInput(what + ": predicted without meshes (run ratbody predict with --meshes)");
  const std::regex name("mesh_([0-9]+)\\.ply");
  for (const auto& e : fs::directory_iterator(s.dir / "meshes", ec)) {
    std::smatch m;
    const std::string file = e.path().filename().string();
    if (std::regex_match(file, m, name)) s.meshes[std::stoi(m[1].str())] = e.path();
  }
  if (s.meshes.empty()) throw BadInput(what + ": meshes/ holds no mesh_FRAME.ply");
  s.faces = geom::read_ply(s.meshes.begin()->second.string()).F;
  return s;
}

Eigen::MatrixXd SurfacesFolder::vertices(int frame) const {
  const fs::path& p = meshes.at(frame);
  geom::Mesh m = geom::read_ply(p.string());
  if (m.F.rows() != faces.rows() || m.F != faces) throw BadInput(p.string() + ": its faces differ from the other meshes'");
  return m.V;
}

io::KeypointTrack recorded_keypoints(const SurfacesFolder& s) {
  const json& k = s.info.at("keypoints");
  const json& r = s.info.at("request");
  const std::string file = k.at("file").get<std::string>();
  std::error_code ec;
  if (!fs::exists(file, ec))
    throw BadInput((s.dir / "surface.json").string() + ": its keypoint file " + file + " is gone (pass --keypoints)");
  std::optional<io::KeypointMap> map;
  if (k.at("map").is_string()) map = io::read_keypoint_map(k.at("map").get<std::string>());
  io::KeypointReadOptions o;
  o.units = io::parse_units(r.value("units", "auto"));
  o.up = io::parse_up_axis(r.value("up", "auto"));
  o.min_score = std::stod(r.value("min_score", "0"));
  o.track = std::stoi(r.value("track", "0"));
  o.session = r.value("session", "");
  // predict records the rat's name, "rat" when none was given (the file's only individual).
  const std::string individual = r.value("individual", "rat");
  o.individual = individual == "rat" ? "" : individual;
  return io::read_keypoints(file, io::parse_keypoint_format(r.value("format", "auto")), map, o);
}

Eigen::MatrixXd to_file_frame(const Eigen::MatrixXd& V, const std::string& up, const std::string& units) {
  // predict rotated the file's up axis onto +z (src/io/keypoints.cpp, rotate_up); this is its inverse.
  Eigen::Matrix3d R;  // file = R * ratbody
  if (up == "+z")
    R.setIdentity();
  else if (up == "-z")
    R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  else if (up == "+y")
    R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  else if (up == "-y")
    R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  else if (up == "+x")
    R << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  else if (up == "-x")
    R << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  else
    throw BadInput("surface.json: up axis '" + up + "' is none of +z -z +y -y +x -x");
  double scale = 1;  // file units per mm
  if (units == "cm")
    scale = 0.1;
  else if (units == "m")
    scale = 0.001;
  else if (units != "mm")
    throw BadInput("surface.json: units '" + units + "' are none of mm cm m");
  return scale * V * R.transpose();
}

}  // namespace ratbody::cli
