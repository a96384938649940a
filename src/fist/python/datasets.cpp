// fist.read_dataset / write_dataset / split_episodes: D4RL and Minari files as dicts of NumPy
// arrays in D4RL's flat layout, the same keys D4RL's get_dataset() returns.
#include <pybind11/stl.h>

#include <optional>

#include <algorithm>
#include <cstring>

#include "fist/common/error.h"
#include "fist/data/hdf5_io.h"
#include "fist/python/bindings.h"

namespace fist::python {

namespace {

const char* kInfoPrefix = "infos/";

// A (rows, cols) array of `T` copied from doubles (or (rows,) when `flat`).
template <typename T>
py::array to_numpy(const std::vector<double>& values, int64_t rows, int64_t cols, bool flat) {
  std::vector<py::ssize_t> shape = flat ? std::vector<py::ssize_t>{rows} : std::vector<py::ssize_t>{rows, cols};
  py::array_t<T> a(shape);
  T* out = a.mutable_data();
  for (size_t i = 0; i < values.size(); ++i) out[i] = static_cast<T>(values[i]);
  return std::move(a);
}

bool exact_in_float32(const std::vector<double>& values) {
  return std::all_of(values.begin(), values.end(),
                     [](double v) { return static_cast<double>(static_cast<float>(v)) == v; });
}

// Reals as the file stores them: `precision`, except float64 where float32 would lose them
// and `keep_if_lossy` (rewards and infos, as write_d4rl does).
py::array reals(const std::vector<double>& values, int64_t rows, int64_t cols, bool flat, Precision precision,
                bool keep_if_lossy) {
  if (precision == Precision::Float64 || (keep_if_lossy && !exact_in_float32(values)))
    return to_numpy<double>(values, rows, cols, flat);
  return to_numpy<float>(values, rows, cols, flat);
}

py::array flags(const std::vector<uint8_t>& values) {
  py::array_t<bool> a(static_cast<py::ssize_t>(values.size()));
  bool* out = a.mutable_data();
  for (size_t i = 0; i < values.size(); ++i) out[i] = values[i] != 0;
  return std::move(a);
}

Precision precision_of(const py::array& a, const std::string& what, const std::string& key) {
  const auto dtype = a.dtype();
  if (dtype.is(py::dtype::of<float>())) return Precision::Float32;
  if (dtype.is(py::dtype::of<double>())) return Precision::Float64;
  throw py::value_error(what + ": '" + key + "' must be float32 or float64 (the file's precision), got " +
                        std::string(py::str(dtype.attr("name"))));
}

Array2D rows_of(py::handle value, const std::string& what, const std::string& key, int64_t rows) {
  py::array a = py::module_::import("numpy").attr("asarray")(value);
  const std::string name = what + ": '" + key + "'";
  if (a.ndim() == 1) a = a.attr("reshape")(-1, 1);
  const auto values = checked_array<double>(a, name, {rows < 0 ? -1 : rows, -1});
  Array2D out(values.shape(0), values.shape(1));
  std::copy(values.data(), values.data() + values.size(), out.values.begin());
  return out;
}

std::vector<double> column(py::handle value, const std::string& what, const std::string& key, int64_t rows) {
  py::array a = py::module_::import("numpy").attr("asarray")(value);
  if (a.ndim() == 2 && a.shape(1) == 1) a = a.attr("reshape")(-1);
  const auto values = checked_array<double>(a, what + ": '" + key + "'", {rows});
  return std::vector<double>(values.data(), values.data() + values.size());
}

std::vector<uint8_t> flag_column(py::handle value, const std::string& what, const std::string& key, int64_t rows) {
  const auto values = column(value, what, key, rows);
  std::vector<uint8_t> out(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i] != 0 && values[i] != 1)
      throw py::value_error(what + ": '" + key + "' must hold 0/1 (or bool), got " + std::to_string(values[i]) +
                            " at row " + std::to_string(i));
    out[i] = values[i] != 0;
  }
  return out;
}

}  // namespace

Dataset dataset_from_dict(const py::dict& arrays, const std::string& what) {
  for (const char* key : {"observations", "actions"})
    if (!arrays.contains(key))
      throw py::value_error(what + ": missing key '" + std::string(key) + "' (D4RL's layout: observations (N, S), "
                            "actions (N, A), rewards, terminals and timeouts (N,), infos/<name> (N, C))");
  Dataset d;
  const py::array observations = py::module_::import("numpy").attr("asarray")(arrays["observations"]);
  d.precision = precision_of(observations, what, "observations");
  d.observations = rows_of(observations, what, "observations", -1);
  const int64_t n = d.observations.rows;
  const py::array actions = py::module_::import("numpy").attr("asarray")(arrays["actions"]);
  if (precision_of(actions, what, "actions") != d.precision)
    throw py::value_error(what + ": 'actions' is " + std::string(py::str(actions.dtype().attr("name"))) + " but 'observations' is " +
                          std::string(py::str(observations.dtype().attr("name"))) + " (the file stores both in one precision)");
  d.actions = rows_of(actions, what, "actions", n);
  d.rewards = arrays.contains("rewards") ? column(arrays["rewards"], what, "rewards", n)
                                         : std::vector<double>(static_cast<size_t>(n), 0.0);
  d.terminals = arrays.contains("terminals") ? flag_column(arrays["terminals"], what, "terminals", n)
                                             : std::vector<uint8_t>(static_cast<size_t>(n), 0);
  d.timeouts = arrays.contains("timeouts") ? flag_column(arrays["timeouts"], what, "timeouts", n)
                                           : std::vector<uint8_t>(static_cast<size_t>(n), 0);
  if (arrays.contains("final_observations")) {
    d.final_observations = rows_of(arrays["final_observations"], what, "final_observations", -1);
    if (d.final_observations.cols != d.observation_dim())
      throw py::value_error(what + ": 'final_observations' has " + std::to_string(d.final_observations.cols) +
                            " columns; expected " + std::to_string(d.observation_dim()) +
                            ", as 'observations' (change it with them, or leave it out)");
  }
  if (arrays.contains("observation_keys")) {
    for (const py::handle item : arrays["observation_keys"]) {
      const auto pair = item.cast<py::tuple>();
      if (pair.size() != 2)
        throw py::value_error(what + ": 'observation_keys' must hold (key, columns) pairs");
      d.observation_keys.push_back({pair[0].cast<std::string>(), pair[1].cast<int64_t>()});
    }
  }
  if (arrays.contains("dataset_id")) d.dataset_id = arrays["dataset_id"].cast<std::string>();
  for (const auto& [key_handle, value] : arrays) {
    const std::string key = py::str(key_handle);
    if (key == "observations" || key == "actions" || key == "rewards" || key == "terminals" || key == "timeouts" ||
        key == "final_observations" || key == "observation_keys" || key == "dataset_id")
      continue;
    if (key.rfind(kInfoPrefix, 0) != 0 || key.size() == std::strlen(kInfoPrefix))
      throw py::value_error(what + ": unknown key '" + key + "' (expected observations, actions, rewards, terminals, "
                            "timeouts, infos/<name>, or Minari's final_observations, observation_keys, dataset_id)");
    d.infos[key.substr(std::strlen(kInfoPrefix))] = rows_of(value, what, key, n);
  }
  d.validate(what);
  return d;
}

py::dict dataset_to_dict(const Dataset& data) {
  py::dict out;
  const int64_t n = data.size();
  out["observations"] = reals(data.observations.values, n, data.observations.cols, false, data.precision, false);
  out["actions"] = reals(data.actions.values, n, data.actions.cols, false, data.precision, false);
  out["rewards"] = reals(data.rewards, n, 1, true, data.precision, true);
  out["terminals"] = flags(data.terminals);
  out["timeouts"] = flags(data.timeouts);
  for (const auto& [name, values] : data.infos)
    out[py::str(kInfoPrefix + name)] = reals(values.values, values.rows, values.cols, false, data.precision, true);
  if (data.final_observations.rows > 0)
    out["final_observations"] = reals(data.final_observations.values, data.final_observations.rows,
                                      data.final_observations.cols, false, data.precision, false);
  if (!data.observation_keys.empty()) {
    py::list keys;
    for (const auto& part : data.observation_keys) keys.append(py::make_tuple(part.key, part.columns));
    out["observation_keys"] = keys;
  }
  if (!data.dataset_id.empty()) out["dataset_id"] = data.dataset_id;
  return out;
}

Dataset dataset_argument(py::handle value, const std::string& name) {
  if (py::isinstance<py::dict>(value)) return dataset_from_dict(value.cast<py::dict>(), name);
  if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__")) {
    const std::string path = path_text(value);
    py::gil_scoped_release release;
    return read_dataset(path);
  }
  throw py::value_error(name + ": expected a dataset file path or a dict of arrays, got a " +
                        std::string(py::str(py::type::handle_of(value).attr("__name__"))));
}

void bind_datasets(py::module_& m) {
  m.def(
      "read_dataset",
      [](const py::object& path, bool load_infos, const std::optional<std::vector<std::string>>& observation_keys) {
        const std::string p = path_text(path);
        ReadOptions o;
        o.load_infos = load_infos;
        if (observation_keys) {
          if (observation_keys->empty()) throw py::value_error(p + ": observation_keys is empty; name at least one key");
          o.observation_keys = *observation_keys;
        }
        Dataset d;
        {
          py::gil_scoped_release release;
          d = read_dataset(p, o);
        }
        return dataset_to_dict(d);
      },
      py::arg("path"), py::arg("load_infos") = true, py::arg("observation_keys") = py::none(),
      "Reads a D4RL-layout or Minari-layout HDF5 file (or a Minari dataset directory) into a dict in D4RL's\n"
      "flat layout: observations (N, S) and actions (N, A) as float32 or float64 (as the file stores them),\n"
      "rewards (N,), terminals and timeouts (N,) as bool, and infos/<name> (N, C). A Minari file is\n"
      "flattened: each episode's last row ends it and its final observation goes to final_observations\n"
      "(E, S). A dictionary observation is flattened from observation_keys (a list, e.g.\n"
      "['observation', 'desired_goal']; default: D4RL's flat observation for D4RL's datasets, see\n"
      "docs/data.md), recorded as observation_keys: [(key, columns), ...]; metadata.json's dataset_id as\n"
      "dataset_id.");
  m.def(
      "write_dataset",
      [](const py::object& path, const py::dict& data, bool gzip, int gzip_level, const std::string& layout,
         const std::optional<std::string>& dataset_id, const std::optional<std::vector<double>>& action_low,
         const std::optional<std::vector<double>>& action_high, bool drop_last_step) {
        const std::string p = path_text(path);
        const Dataset d = dataset_from_dict(data, p);
        WriteOptions o;
        o.gzip = gzip;
        o.gzip_level = gzip_level;
        if (layout == "minari") o.layout = DatasetLayout::Minari;
        else if (layout != "d4rl") throw py::value_error(p + ": layout must be 'd4rl' or 'minari', got '" + layout + "'");
        if (o.layout == DatasetLayout::D4RL && (dataset_id || action_low || action_high || drop_last_step))
          throw py::value_error(p + ": dataset_id, action_low, action_high and drop_last_step apply to layout='minari'");
        o.dataset_id = dataset_id ? *dataset_id : d.dataset_id;
        if (action_low) o.action_low = *action_low;
        if (action_high) o.action_high = *action_high;
        o.drop_last_step = drop_last_step;
        py::gil_scoped_release release;
        write_dataset(p, d, o);
      },
      py::arg("path"), py::arg("data"), py::arg("gzip") = false, py::arg("gzip_level") = 4, py::arg("layout") = "d4rl",
      py::arg("dataset_id") = py::none(), py::arg("action_low") = py::none(), py::arg("action_high") = py::none(),
      py::arg("drop_last_step") = false,
      "Writes a dict in D4RL's flat layout (as read_dataset returns), atomically.\n"
      "layout='d4rl': one HDF5 file. layout='minari': Minari's dataset folder, path/data/main_data.hdf5\n"
      "and path/data/metadata.json, readable by minari.MinariDataset(path + '/data'); it needs\n"
      "final_observations (E, S), one per episode, unless drop_last_step=True (each episode's last row\n"
      "becomes its final observation). observation_keys, when given, store the observations as a\n"
      "dictionary; dataset_id defaults to the folder's name; action_low/action_high bound action_space.\n"
      "observations and actions must share one dtype, float32 or float64: the file's precision.\n"
      "rewards, terminals and timeouts default to zeros; other keys must be infos/<name> with N rows.\n"
      "Reading the file back gives the same arrays bit for bit (a float32 file keeps a rewards or infos\n"
      "array as float64 where float32 cannot hold it exactly, and returns it so).");
  m.def(
      "split_episodes",
      [](const py::dict& data, bool on_terminals, bool on_timeouts, double position_jump, int position_dims) {
        const Dataset d = dataset_from_dict(data, "data");
        EpisodeSplitOptions o;
        o.on_terminals = on_terminals;
        o.on_timeouts = on_timeouts;
        o.position_jump = position_jump;
        o.position_dims = position_dims;
        if (position_dims < 1 || position_dims > d.observation_dim())
          throw py::value_error("position_dims: expected 1.." + std::to_string(d.observation_dim()) + ", got " +
                                std::to_string(position_dims));
        const auto episodes = split_episodes(d, o);
        py::array_t<int64_t> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(episodes.size()), 2});
        int64_t* w = out.mutable_data();
        for (const auto& e : episodes) {
          *w++ = e.begin;
          *w++ = e.end;
        }
        return out;
      },
      py::arg("data"), py::arg("on_terminals") = true, py::arg("on_timeouts") = true, py::arg("position_jump") = 0.0,
      py::arg("position_dims") = 2,
      "The episodes of a dataset dict as an (E, 2) int64 array of [begin, end) row ranges: an episode ends\n"
      "after a terminal or timeout row (and, with position_jump > 0, where the first position_dims\n"
      "observation values jump by more than it); the last ends at N.");
}

}  // namespace fist::python
