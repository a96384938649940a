// NumPy conversions shared by the module's parts, and fist::Error as a Python exception.
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>

#include "fist/common/error.h"
#include "fist/python/bindings.h"

namespace fist::python {

void bind_errors(py::module_& m) {
  // A ValueError, so that `except ValueError` catches every bad input: a wrong file, key or value.
  py::register_exception<Error>(m, "Error", PyExc_ValueError);
}

std::string path_text(py::handle path) { return py::str(py::module_::import("os").attr("fspath")(path)); }

std::string shape_text(const std::vector<int64_t>& shape, const std::string& any) {
  std::ostringstream s;
  s << '(';
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s << ", ";
    if (shape[i] < 0)
      s << any;
    else
      s << shape[i];
  }
  if (shape.size() == 1) s << ',';
  s << ')';
  return s.str();
}

namespace {

std::string given_shape(const py::array& a) {
  std::vector<int64_t> shape(a.shape(), a.shape() + a.ndim());
  return shape_text(shape);
}

}  // namespace

template <typename T>
CArray<T> checked_array(py::handle value, const std::string& name,
                           const std::vector<int64_t>& shape) {
  if (value.is_none()) throw py::value_error(name + ": expected an array of shape " + shape_text(shape) + ", got None");
  py::array a;
  try {
    // An array is taken as it is (the policy's step passes one every call); anything else goes
    // through numpy.asarray.
    a = py::isinstance<py::array>(value) ? py::reinterpret_borrow<py::array>(value)
                                         : py::array(py::module_::import("numpy").attr("asarray")(value));
  } catch (py::error_already_set& e) {
    throw py::value_error(name + ": expected an array of shape " + shape_text(shape) + ", got a " +
                          std::string(py::str(py::type::handle_of(value).attr("__name__"))) + " (" + e.what() + ")");
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
    throw py::value_error(name + ": expected a real-valued array of shape " + shape_text(shape) + ", got dtype " +
                          std::string(py::str(a.dtype().attr("name"))));
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(static_cast<py::ssize_t>(i)) == shape[i];
  if (!ok)
    throw py::value_error(name + ": expected shape " + shape_text(shape) + ", got " + given_shape(a));
  return CArray<T>::ensure(a);
}

template CArray<double> checked_array<double>(py::handle, const std::string&,
                                                                     const std::vector<int64_t>&);
template CArray<float> checked_array<float>(py::handle, const std::string&,
                                                                   const std::vector<int64_t>&);

}  // namespace fist::python
