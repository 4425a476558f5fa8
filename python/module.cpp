// The Python module ratbody._ratbody (imported by python/ratbody/__init__.py): keypoint files, models, predictions.
// The library's errors become Python exceptions with the same messages: InputError (a ValueError: bad input, a
// file or an argument) and GpuError (a RuntimeError: the Vulkan runtime).
#include "bindings.hpp"
#include "ratbody/error.hpp"

PYBIND11_MODULE(_ratbody, m) {
  namespace py = pybind11;
  m.doc() = "ratbody: dense rat body surfaces from sparse 3D keypoints";
  m.attr("__version__") = RATBODY_VERSION;
  py::register_exception<ratbody::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<ratbody::GpuError>(m, "GpuError", PyExc_RuntimeError);
  ratbody::python::bind_keypoints(m);
  ratbody::python::bind_model(m);
}
