// ratbody.Model (a trained model on a chosen backend and device), its predict, ratbody.Prediction, ratbody.devices.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>

#include "bindings.hpp"
#include "prediction.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/error.hpp"
#include "ratbody/gpu/context.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/model/checkpoint.hpp"

namespace ratbody::python {
namespace {

// A model (or an ensemble of models sharing keypoints and points) loaded onto its own backend. One call at a
// time: predict runs without the GIL, and the models and their backend are not safe to use from two threads at once.
class Model {
 public:
  Model(const std::vector<std::filesystem::path>& paths, const std::string& backend, const std::string& device) {
    if (paths.empty()) throw InputError("Model: no model file given");
    if (backend == "vk") {
      gpu::ContextOptions co;
      co.device = device;
      context_ = std::make_shared<gpu::Context>(co);
      backend_ = make_vk_backend(context_);
    } else if (backend == "ref") {
      if (!device.empty()) throw InputError("Model: device '" + device + "' is for the vk backend; the ref backend runs on the CPU");
      backend_ = make_ref_backend();
    } else {
      throw InputError("Model: backend must be vk or ref, got '" + backend + "'");
    }
    for (const auto& p : paths) {
      paths_.push_back(p.string());
      models_.push_back(model::load_checkpoint(p.string(), *backend_));
      const auto &first = models_.front()->canonical(), &c = models_.back()->canonical();
      if (c.keypoint_names != first.keypoint_names || c.point_names != first.point_names)
        throw InputError("Model: " + p.string() + " has other keypoints or points than " + paths_.front() +
                         " (an ensemble's models share them)");
    }
  }

  PredictionResult predict(const PredictionRequest& r) {
    const std::lock_guard<std::mutex> one_at_a_time(mutex_);
    std::vector<model::RatBodyFormer*> members;
    for (auto& m : models_) members.push_back(m.get());
    return python::predict(members, r);
  }

  const model::CanonicalModel& canonical() const { return models_.front()->canonical(); }
  // The file, or an ensemble's files joined by commas (as `ratbody predict --model` takes them).
  std::string path() const {
    std::string s;
    for (const auto& p : paths_) s += (s.empty() ? "" : ",") + p;
    return s;
  }
  const std::vector<std::string>& paths() const { return paths_; }
  std::string backend() const { return backend_->name(); }
  std::string device() const { return context_ ? context_->device().name : "cpu"; }
  std::vector<std::string> validation_messages() const { return context_ ? context_->validation_messages() : std::vector<std::string>{}; }

 private:
  std::vector<std::string> paths_;
  std::shared_ptr<gpu::Context> context_;  // vk only
  std::unique_ptr<Backend> backend_;
  std::vector<std::unique_ptr<model::RatBodyFormer>> models_;  // on backend_: declared after it, so destroyed before it
  std::mutex mutex_;
};

// A prediction and the faces its meshes use, held for NumPy to view.
struct Prediction {
  PredictionResult r;
  std::vector<std::string> point_names;
  std::vector<int32_t> faces;  // M × 3 when meshes were asked for
  size_t num_vertices = 0;
};

// The keypoints argument of predict: a Keypoints from read_keypoints (the model's keypoints taken from it by name, as
// `ratbody predict` does: a model trained without eyes uses 8 of the 10; its frame numbers used) or an array
// frames x K x 3 in the model's keypoint order.
void take_keypoints(const py::object& keypoints, const std::optional<std::vector<int>>& frames, const Model& model,
                    PredictionRequest& r) {
  const auto& names = model.canonical().keypoint_names;
  const py::ssize_t K = static_cast<py::ssize_t>(names.size());
  if (py::isinstance<io::KeypointTrack>(keypoints)) {
    const auto& t = keypoints.cast<const io::KeypointTrack&>();
    if (frames) throw InputError("predict: frames= is for an array; Keypoints carry their own frame numbers");
    std::vector<size_t> column;
    for (const auto& name : names) {
      const auto it = std::find(t.keypoint_names.begin(), t.keypoint_names.end(), name);
      if (it == t.keypoint_names.end()) throw InputError(t.source_path + ": has no keypoint " + name + ", which the model uses");
      column.push_back(static_cast<size_t>(it - t.keypoint_names.begin()));
    }
    const size_t T = t.num_keypoints();
    r.xyz.resize(t.num_frames() * names.size() * 3);
    for (size_t f = 0; f < t.num_frames(); ++f)
      for (size_t k = 0; k < names.size(); ++k)
        for (int c = 0; c < 3; ++c) r.xyz[(f * names.size() + k) * 3 + c] = t.xyz[(f * T + column[k]) * 3 + c];
    r.frames = t.frames;
    return;
  }
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(keypoints);
  if (!a) throw InputError("predict: keypoints must be a ratbody.Keypoints or an array of numbers, frames x " + std::to_string(K) + " x 3");
  if (a.ndim() != 3 || a.shape(1) != K || a.shape(2) != 3) {
    std::string shape;
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    throw InputError("predict: keypoints have shape (" + shape + "); the model takes frames x " + std::to_string(K) +
                     " x 3, in the order of Model.keypoint_names");
  }
  r.xyz.assign(a.data(), a.data() + a.size());
  if (frames) {
    if (frames->size() != static_cast<size_t>(a.shape(0)))
      throw InputError("predict: " + std::to_string(frames->size()) + " frame numbers for " + std::to_string(a.shape(0)) + " frames");
    r.frames = *frames;
  } else {
    r.frames.resize(a.shape(0));
    for (size_t f = 0; f < r.frames.size(); ++f) r.frames[f] = static_cast<int>(f);
  }
}

// smooth=None | "auto" | a σ in frames.
void take_smoothing(const py::object& smooth, PredictionRequest& r) {
  if (smooth.is_none()) return;
  if (py::isinstance<py::str>(smooth)) {
    if (smooth.cast<std::string>() != "auto")
      throw InputError("predict: smooth must be None, 'auto' or a sigma in frames, got '" + smooth.cast<std::string>() + "'");
    r.smoothing = PredictionRequest::Smoothing::automatic;
    return;
  }
  if (!py::isinstance<py::int_>(smooth) && !py::isinstance<py::float_>(smooth))
    throw InputError("predict: smooth must be None, 'auto' or a sigma in frames");
  r.smoothing = PredictionRequest::Smoothing::sigma;
  r.smoothing_sigma_frames = smooth.cast<double>();
}

// floor: 'paws' | 'none' | a height in mm.
void take_floor(const py::object& floor, PredictionRequest& r) {
  using S = model::FloorBound::Source;
  if (py::isinstance<py::str>(floor)) {
    const std::string f = floor.cast<std::string>();
    if (f == "paws") r.floor.source = S::lowest_paw;
    else if (f == "none") r.floor.source = S::none;
    else throw InputError("predict: floor must be 'paws', 'none' or a height in mm, got '" + f + "'");
    return;
  }
  if (py::isinstance<py::bool_>(floor) || (!py::isinstance<py::int_>(floor) && !py::isinstance<py::float_>(floor)))
    throw InputError("predict: floor must be 'paws', 'none' or a height in mm");
  const double z = floor.cast<double>();
  if (!std::isfinite(z)) throw InputError("predict: floor must be a finite height in mm");
  r.floor.source = S::stated, r.floor.z_mm = z;
}

}  // namespace

void bind_model(py::module_& m) {
  py::class_<Prediction>(m, "Prediction", "What Model.predict gives: surface points per frame and, when asked for, whole surfaces.")
      .def_property_readonly(
          "points", [](py::object self) {
            const auto& p = self.cast<const Prediction&>();
            return view(p.r.points, {py::ssize_t(p.r.frames.size()), py::ssize_t(p.point_names.size()), 3}, self);
          },
          "frames x N x 3 float32, mm; NaN in frames that could not be predicted (too few keypoints)")
      .def_property_readonly(
          "predicted", [](py::object self) {
            const auto& p = self.cast<const Prediction&>();
            return view_flags(p.r.predicted, {py::ssize_t(p.r.frames.size())}, self);
          },
          "frames bool: True where the frame was predicted")
      .def_property_readonly(
          "frames", [](py::object self) {
            const auto& p = self.cast<const Prediction&>();
            return view(p.r.frames, {py::ssize_t(p.r.frames.size())}, self);
          },
          "frame numbers (int32)")
      .def_property_readonly(
          "vertices", [](py::object self) -> py::object {
            const auto& p = self.cast<const Prediction&>();
            if (p.r.vertices.empty()) return py::none();
            return view(p.r.vertices, {py::ssize_t(p.r.frames.size()), py::ssize_t(p.num_vertices), 3}, self);
          },
          "frames x V x 3 float32, mm: the dense surface of each frame (NaN where not predicted); None without meshes=True")
      .def_property_readonly(
          "faces", [](py::object self) -> py::object {
            const auto& p = self.cast<const Prediction&>();
            if (p.r.vertices.empty()) return py::none();
            return view(p.faces, {py::ssize_t(p.faces.size() / 3), 3}, self);
          },
          "M x 3 int32 vertex indices (the same for every frame); None without meshes=True")
      .def_property_readonly(
          "spread", [](py::object self) -> py::object {
            const auto& p = self.cast<const Prediction&>();
            if (p.r.spread_mm.empty()) return py::none();
            return view(p.r.spread_mm, {py::ssize_t(p.r.frames.size()), py::ssize_t(p.point_names.size())}, self);
          },
          "frames x N float32, mm, for an ensemble: each point's RMS distance of the models' points from their mean "
          "(ratbody predict's spread_mm); NaN where not predicted; None for one model")
      .def_readonly("point_names", &Prediction::point_names)
      .def_property_readonly("new_rat", [](const Prediction& p) { return p.r.new_rat; },
                             "True when the individual is not one the model met (its parameters came from the met rats)")
      .def_property_readonly("size", [](const Prediction& p) { return p.r.size; }, "the rat's size (model units)")
      .def_property_readonly("guises", [](const Prediction& p) { return p.r.guises; },
                             "how many met rats' guises a new rat's points were predicted in")
      .def_property_readonly("smoothing_sigma", [](const Prediction& p) { return p.r.smoothing_sigma_frames; },
                             "the sigma (frames) each keypoint was smoothed with; empty when not smoothed")
      .def("__len__", [](const Prediction& p) { return p.r.frames.size(); });

  py::class_<Model>(m, "Model",
                    "A trained model (`ratbody train`'s .safetensors), or an ensemble of them, on a backend: vk (Vulkan) or ref "
                    "(CPU references).")
      .def(py::init([](const std::filesystem::path& path, const std::string& backend, const std::string& device) {
             py::gil_scoped_release free;
             return std::make_unique<Model>(std::vector<std::filesystem::path>{path}, backend, device);
           }),
           py::arg("path"), py::kw_only(), py::arg("backend") = "vk", py::arg("device") = "",
           "backend: vk or ref. device: a Vulkan device by index or name substring (ratbody.devices()); empty: "
           "$RATBODY_DEVICE, else the best one.")
      .def(py::init([](const std::vector<std::filesystem::path>& paths, const std::string& backend, const std::string& device) {
             py::gil_scoped_release free;
             return std::make_unique<Model>(paths, backend, device);
           }),
           py::arg("paths"), py::kw_only(), py::arg("backend") = "vk", py::arg("device") = "",
           "An ensemble: a list of model files with the same keypoints and points. predict gives the mean of their "
           "points and, in Prediction.spread, each point's RMS distance of the models from it.")
      .def(
          "predict",
          [](Model& self, const py::object& keypoints, const std::optional<std::vector<int>>& frames,
             const std::string& individual, bool new_rat_guises, bool meshes, const py::object& smooth, const py::object& floor) {
            PredictionRequest r;
            take_keypoints(keypoints, frames, self, r);
            take_smoothing(smooth, r);
            take_floor(floor, r);
            r.individual = individual;
            r.new_rat_guises = new_rat_guises;
            r.meshes = meshes;
            auto p = std::make_unique<Prediction>();
            {
              py::gil_scoped_release free;
              p->r = self.predict(r);
            }
            const auto& cm = self.canonical();
            p->point_names = cm.point_names;
            if (meshes) {
              p->num_vertices = cm.surface.num_vertices();
              for (int f = 0; f < cm.surface.num_faces(); ++f)
                for (int c = 0; c < 3; ++c) p->faces.push_back(cm.surface.F(f, c));
            }
            return p;
          },
          py::arg("keypoints"), py::kw_only(), py::arg("frames") = py::none(), py::arg("individual") = "rat",
          py::arg("new_rat_guises") = true, py::arg("meshes") = false, py::arg("smooth") = py::none(), py::arg("floor") = "paws",
          R"(Surface points (and with meshes=True whole surfaces) from one rat's keypoints, as `ratbody predict` gives them.

keypoints: a Keypoints (read_keypoints; the model's keypoints taken by name) or an array frames x K x 3 (mm, +z
           up, in Model.keypoint_names' order, NaN where missing).
frames: frame numbers for an array (default 0, 1, ...); they order the frames in time for smoothing.
individual: the rat; one the model has not met (Model.rats) is predicted from the met rats' parameters at its own
            size, and with new_rat_guises each of its points in the guise of the met rat that carries its bead.
smooth: None, 'auto' (sigma per keypoint by cross-validation) or a sigma in frames: keypoints smoothed in time first.
floor: with meshes, the floor the surface may not go more than 2 mm through: 'paws' (the lowest observed paw of
       each frame, as `ratbody predict --floor paws`), 'none', or a height in mm (+z up).
Runs without the GIL; one call at a time per Model. Raises InputError on bad input.)")
      .def_property_readonly("keypoint_names", [](const Model& s) { return s.canonical().keypoint_names; })
      .def_property_readonly("point_names", [](const Model& s) { return s.canonical().point_names; })
      .def_property_readonly("rats", [](const Model& s) {
        std::vector<std::string> r;
        for (const auto& p : s.canonical().rats) r.push_back(p.individual);
        return r;
      }, "the individuals the model met")
      .def_property_readonly("num_vertices", [](const Model& s) { return s.canonical().surface.num_vertices(); },
                             "vertices of the dense surface")
      .def_property_readonly("path", &Model::path, "the model file (an ensemble's files joined by commas)")
      .def_property_readonly("paths", &Model::paths, "the model files (one, or an ensemble's)")
      .def_property_readonly("backend", &Model::backend)
      .def_property_readonly("device", &Model::device, "the Vulkan device's name, or 'cpu' for the ref backend")
      .def("validation_messages", &Model::validation_messages,
           "the Khronos validation layer's messages so far (vk with RATBODY_VALIDATION=1; the tests expect none)")
      .def("__repr__", [](const Model& s) {
        return "<ratbody.Model " + s.path() + " on " + s.backend() + " (" + s.device() + "): " +
               std::to_string(s.canonical().K()) + " keypoints -> " + std::to_string(s.canonical().N()) + " points>";
      });

  m.def(
      "devices",
      [] {
        py::gil_scoped_release free;
        std::vector<std::string> names;
        for (const auto& d : gpu::Context::list_devices()) names.push_back(d.name);
        return names;
      },
      "The Vulkan devices, in index order (Model(device=...) takes an index or a name substring).");
}

}  // namespace ratbody::python
