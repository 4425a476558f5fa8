// ratbody.read_keypoints and ratbody.Keypoints: every keypoint file the CLI reads (io::read_keypoints), with a map,
// units and up axis, as NumPy arrays in the model's keypoint order.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>

#include "bindings.hpp"
#include "ratbody/io/keypoints.hpp"

namespace ratbody::python {

void bind_keypoints(py::module_& m) {
  using io::KeypointTrack;
  py::class_<KeypointTrack>(m, "Keypoints",
                            "The model's keypoints read from a lab's file (read_keypoints): xyz is frames x K x 3 in mm, +z up, "
                            "NaN where a keypoint is missing.")
      .def_property_readonly(
          "xyz", [](py::object self) {
            const auto& t = self.cast<const KeypointTrack&>();
            return view(t.xyz, {py::ssize_t(t.num_frames()), py::ssize_t(t.num_keypoints()), 3}, self);
          },
          "frames x K x 3 float32, mm, +z up; NaN where not observed (read-only; copy it to change it)")
      .def_property_readonly(
          "observed", [](py::object self) {
            const auto& t = self.cast<const KeypointTrack&>();
            return view_flags(t.observed, {py::ssize_t(t.num_frames()), py::ssize_t(t.num_keypoints())}, self);
          },
          "frames x K bool")
      .def_property_readonly(
          "frames", [](py::object self) {
            const auto& t = self.cast<const KeypointTrack&>();
            return view(t.frames, {py::ssize_t(t.num_frames())}, self);
          },
          "the file's frame numbers (int32)")
      .def_readonly("names", &KeypointTrack::keypoint_names, "the K keypoint names, in order (the model's)")
      .def_readonly("source_format", &KeypointTrack::source_format, "ratbody, anipose, dannce, sleap or dlc")
      .def_readonly("source_path", &KeypointTrack::source_path)
      .def_readonly("source_units", &KeypointTrack::source_units, "the file's units: mm (checked or stated), or cm / m (converted)")
      .def_readonly("source_up", &KeypointTrack::source_up, "the file's up axis: +z (checked or stated), or the one rotated onto +z")
      .def("__len__", &KeypointTrack::num_frames)
      .def("__repr__", [](const KeypointTrack& t) {
        return "<ratbody.Keypoints " + t.source_path + " (" + t.source_format + ", " + t.source_units + ", up " + t.source_up +
               "): " + std::to_string(t.num_frames()) + " frames x " + std::to_string(t.num_keypoints()) + " keypoints>";
      });

  m.def(
      "read_keypoints",
      [](const std::filesystem::path& path, const std::optional<std::filesystem::path>& map, const std::string& format,
         const std::string& units, const std::string& up, double min_score, int track, const std::string& session,
         const std::string& individual) {
        py::gil_scoped_release free;
        io::KeypointReadOptions o;
        o.units = io::parse_units(units);
        o.up = io::parse_up_axis(up);
        o.min_score = min_score;
        o.track = track;
        o.session = session;
        o.individual = individual;
        std::optional<io::KeypointMap> km;
        if (map) km = io::read_keypoint_map(map->string());
        return io::read_keypoints(path.string(), io::parse_keypoint_format(format), km, o);
      },
      py::arg("path"), py::kw_only(), py::arg("map") = py::none(), py::arg("format") = "auto", py::arg("units") = "auto",
      py::arg("up") = "auto", py::arg("min_score") = 0.0, py::arg("track") = 0, py::arg("session") = "",
      py::arg("individual") = "",
      R"(Reads a lab's 3D keypoint file as `ratbody predict --keypoints` does (docs/input-formats.md).

path: Anipose CSV, DANNCE .mat, sleap-anipose .h5, DeepLabCut .csv/.h5, or a ratbody dataset (folder).
map: a keypoint map (JSON, assets/maps/) naming which of the file's points is which model keypoint; needed for
     files that store no names (DANNCE, sleap-anipose, DLC HDF5).
format: auto | ratbody | anipose | dannce | sleap | dlc.
units: auto (check the file is in mm) | mm | cm | m (convert).
up: auto (check +z is up) | +z | -z | +y | -y | +x | -x (the file's up axis, rotated onto +z).
min_score: points scored below this are missing. track: sleap-anipose's track.
session, individual: a ratbody dataset's session and individual (multi-animal DLC: the individual).
Raises InputError, naming the file and the line or field, on anything wrong.)");
}

}  // namespace ratbody::python
