// The pieces of the Python module `ratbody._ratbody` (python/module.cpp puts them together), and how they hand
// arrays to NumPy.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <vector>

namespace ratbody::python {

namespace py = pybind11;

void bind_keypoints(py::module_& m);  // Keypoints, read_keypoints
void bind_model(py::module_& m);      // Model, Prediction, devices

// A read-only NumPy array of `shape` over `data`, which `owner` (the Python object holding it) keeps alive: no
// copy, and the object's data cannot be changed through it.
template <class T>
py::array view(const std::vector<T>& data, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array a(py::dtype::of<T>(), std::move(shape), {}, data.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// The same for 0/1 flags, as NumPy booleans (one byte each, like uint8_t).
inline py::array view_flags(const std::vector<uint8_t>& data, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array a(py::dtype("bool"), std::move(shape), {}, data.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

}  // namespace ratbody::python
