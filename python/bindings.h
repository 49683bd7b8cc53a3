#pragma once
// What the binding files of `import pointmaml` share: NumPy views of the library's vectors (no
// copy: the array keeps the owning Python object alive), copies into them, and JSON to Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/room.h"

namespace pointmaml::python {

namespace py = pybind11;

/// A cloud as Python sees it: the readers' Room plus the per-point confidence a PLY may carry.
struct Cloud {
  Room room;
  std::vector<float> confidence;  // [P] or empty
};

/// A C-contiguous NumPy view of v with `shape`, kept alive by `owner` (the object holding v).
template <typename T>
py::array_t<T> view(std::vector<T>& v, const std::vector<py::ssize_t>& shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t s = static_cast<py::ssize_t>(sizeof(T));
  for (size_t i = shape.size(); i-- > 0;) {
    strides[i] = s;
    s *= shape[i];
  }
  return py::array_t<T>(shape, strides, v.data(), owner);
}

/// The same, or None when v is empty (a cloud without colour, labels or confidence).
template <typename T>
py::object view_or_none(std::vector<T>& v, const std::vector<py::ssize_t>& shape, py::handle owner) {
  if (v.empty()) return py::none();
  return view(v, shape, owner);
}

/// Copies an array (any dtype, cast by NumPy to T) into v after checking its shape:
/// `cols` columns (0: one-dimensional), `rows` rows (-1: any). Error naming `where` otherwise.
template <typename T>
int64_t assign(std::vector<T>& v, const py::array& in, int64_t cols, int64_t rows, const std::string& where) {
  auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(in);
  PM_CHECK(a, where, ": expected an array convertible to ", py::str(py::dtype::of<T>()).cast<std::string>(), ", got ",
           py::str(in.dtype()).cast<std::string>());
  const int64_t want_dims = cols > 0 ? 2 : 1;
  PM_CHECK(a.ndim() == want_dims && (cols == 0 || a.shape(1) == cols), where, ": expected shape ",
           cols > 0 ? "[N, " + std::to_string(cols) + "]" : std::string("[N]"), ", got ndim ", a.ndim(),
           a.ndim() >= 2 ? ", shape[1] " + std::to_string(a.shape(1)) : std::string());
  const int64_t n = a.ndim() > 0 ? a.shape(0) : 0;
  PM_CHECK(rows < 0 || n == rows, where, ": expected ", rows, " rows (one per point), got ", n);
  v.assign(a.data(), a.data() + a.size());
  return n;
}

/// nlohmann::json → the Python object json.loads would give.
inline py::object to_python(const Json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

/// Python object → nlohmann::json (through json.dumps).
inline Json from_python(const py::handle& o, const std::string& where) {
  return parse_json(py::module_::import("json").attr("dumps")(o).cast<std::string>(), where);
}

void bind_io(py::module_& m);
void bind_data(py::module_& m);
void bind_episodes(py::module_& m);
void bind_model(py::module_& m);
void bind_viz(py::module_& m);

}  // namespace pointmaml::python
