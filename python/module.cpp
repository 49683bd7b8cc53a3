// import pointmaml: the C++ module `pointmaml._pointmaml` (the package's __init__.py re-exports it
// and adds the torch conversions). Errors keep the library's messages.
#include "bindings.h"

PYBIND11_MODULE(_pointmaml, m) {
  namespace py = pybind11;
  m.doc() = "pointmaml: few-shot semantic segmentation of 3D point clouds (PointNet + MAML)";
  m.attr("__version__") = POINTMAML_VERSION;
  // pointmaml::Error → pointmaml.Error, a RuntimeError and a ValueError (bad input is the usual cause).
  const py::tuple bases = py::make_tuple(py::handle(PyExc_RuntimeError), py::handle(PyExc_ValueError));
  py::register_exception<pointmaml::Error>(m, "Error", bases);
  pointmaml::python::bind_io(m);
  pointmaml::python::bind_data(m);
  pointmaml::python::bind_episodes(m);
  pointmaml::python::bind_model(m);
  pointmaml::python::bind_viz(m);
}
