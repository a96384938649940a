#pragma once
// The parts of the `fist` Python module, one file each, and the NumPy conversions they share.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fist/data/dataset.h"

namespace fist::python {

namespace py = pybind11;

// A C-contiguous NumPy array of T (converted on the way in when the caller's is not one).
template <typename T>
using CArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

void bind_errors(py::module_& m);        // fist.Error (a ValueError) for every fist::Error
void bind_datasets(py::module_& m);      // datasets.cpp
void bind_environments(py::module_& m);  // environments.cpp
void bind_networks(py::module_& m);      // networks.cpp
void bind_policy(py::module_& m);        // policy.cpp
void bind_commands(py::module_& m);      // commands.cpp

// A C-contiguous array of `T` holding `value` (a NumPy array or anything numpy.asarray takes),
// with as many dimensions as `shape` and each size equal to its entry (-1: any). No copy is made
// when `value` already is one; a real-valued array of another dtype is converted. Anything else
// raises ValueError naming `name`, the expected shape and what was given.
template <typename T>
CArray<T> checked_array(py::handle value, const std::string& name,
                      const std::vector<int64_t>& shape);

// "(N, 4)": `shape` with -1 written as `any`.
std::string shape_text(const std::vector<int64_t>& shape, const std::string& any = "N");

// A dict of NumPy arrays in D4RL's flat layout (observations, actions, rewards, terminals,
// timeouts, infos/<name>) as a Dataset; `what` names it in errors (a file path, "data").
Dataset dataset_from_dict(const py::dict& arrays, const std::string& what);
// A Dataset as that dict: observations, actions and rewards in the dataset's precision, flags as
// bool, each infos/<name> as (N, C) in the precision the file stores it in.
py::dict dataset_to_dict(const Dataset& data);
// A path given as str or os.PathLike (os.fspath), as text.
std::string path_text(py::handle path);

// A dataset given as a path (read from the file) or as a dict of arrays.
Dataset dataset_argument(py::handle value, const std::string& name);

}  // namespace fist::python
