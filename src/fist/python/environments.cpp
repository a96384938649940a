// fist.make_env: any registered task's environment and episode scorer with Gymnasium's calling
// convention (reset(seed=..., options=...) -> (obs, info); step(action) -> (obs, reward,
// terminated, truncated, info)), without depending on Gymnasium.
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>

#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/python/bindings.h"
#include "fist/tasks/registry.h"

namespace fist::python {

namespace {

// A scene setting given in Python as the command line would take it: a path, a string, or numbers
// (target=(6, 6) as "6,6").
std::string scene_option_text(py::handle value) {
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::hasattr(value, "__fspath__")) return path_text(value);
  if (py::isinstance<py::tuple>(value) || py::isinstance<py::list>(value) || py::isinstance<py::array>(value)) {
    std::string text;
    for (const auto item : py::iter(value)) {
      if (!py::isinstance<py::int_>(item) && !py::isinstance<py::float_>(item) &&
          !py::hasattr(item, "__float__"))
        return std::string(py::str(value));
      text += (text.empty() ? "" : ",") + std::string(py::repr(py::float_(py::reinterpret_borrow<py::object>(item))));
    }
    return text;
  }
  return std::string(py::str(value));
}

// fist.Box: a box-shaped space as Gymnasium's spaces.Box describes one (shape, dtype, low, high),
// with its contains() and a seedable sample(); fist.gymnasium's environments hand out the
// gymnasium.spaces.Box of the same values.
class Box {
 public:
  Box(std::vector<double> low, std::vector<double> high) : low_(std::move(low)), high_(std::move(high)) {}

  py::tuple shape() const { return py::make_tuple(low_.size()); }
  py::array_t<double> low() const { return py::array_t<double>(static_cast<py::ssize_t>(low_.size()), low_.data()); }
  py::array_t<double> high() const { return py::array_t<double>(static_cast<py::ssize_t>(high_.size()), high_.data()); }
  // A float64 array of the box's shape within its bounds (NaN never is).
  bool contains(py::handle x) const {
    py::array a;
    try {
      a = py::array::ensure(x);
    } catch (const py::error_already_set&) {
      return false;
    }
    const std::string kind = a ? a.dtype().attr("kind").cast<std::string>() : std::string();
    if (!a || a.ndim() != 1 || a.shape(0) != static_cast<py::ssize_t>(low_.size()) ||
        (kind != "f" && kind != "i" && kind != "u"))
      return false;
    const auto v = a.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    for (size_t k = 0; k < low_.size(); ++k) {
      const double value = v.data()[k];
      if (!(value >= low_[k] && value <= high_[k])) return false;
    }
    return true;
  }
  // Uniform within bounded coordinates; a standard normal where unbounded (Gymnasium's rule).
  py::array_t<double> sample() {
    py::array_t<double> out(static_cast<py::ssize_t>(low_.size()));
    for (size_t k = 0; k < low_.size(); ++k) {
      const bool lo = std::isfinite(low_[k]), hi = std::isfinite(high_[k]);
      double v = rng_.normal();
      if (lo && hi) v = rng_.uniform(low_[k], high_[k]);
      else if (lo) v = low_[k] + std::fabs(v);
      else if (hi) v = high_[k] - std::fabs(v);
      out.mutable_data()[k] = v;
    }
    return out;
  }
  void seed(uint64_t seed) { rng_.seed_with(seed); }
  bool operator==(const Box& o) const { return low_ == o.low_ && high_ == o.high_; }
  std::string repr() const {
    const auto range = [](const std::vector<double>& v) {
      const bool same = std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front() || (std::isnan(x) && std::isnan(v.front())); });
      return same && !v.empty() ? py::str(py::float_(v.front())).cast<std::string>() : std::string("[...]");
    };
    return "Box(" + range(low_) + ", " + range(high_) + ", (" + std::to_string(low_.size()) + ",), float64)";
  }

 private:
  std::vector<double> low_, high_;
  Rng rng_{0};
};

class TaskEnvironment {
 public:
  TaskEnvironment(const std::string& task_name, std::optional<std::string> variant, std::optional<int> max_steps,
                  std::optional<std::string> render_mode, int width, int height, const py::kwargs& scene_kwargs)
      : task_(&find_task(task_name)), render_mode_(std::move(render_mode)), width_(width), height_(height) {
    if (render_mode_ && *render_mode_ != "rgb_array")
      throw py::value_error("render_mode: expected None or 'rgb_array', got '" + *render_mode_ + "'");
    if (width < 1 || height < 1 || width > 4096 || height > 4096)
      throw py::value_error("width, height: expected 1..4096 pixels each, got " + std::to_string(width) + " x " +
                            std::to_string(height));
    variant_ = variant ? *variant : task_->variants().front();
    task_->check_variant(variant_);
    std::map<std::string, std::string> options;
    std::string known;
    for (const auto& o : task_->scene_options()) known += (known.empty() ? "" : ", ") + o.name;
    for (const auto& [key, value] : scene_kwargs) {
      std::string name = py::str(key);
      for (char& c : name)
        if (c == '_') c = '-';
      bool found = false;
      for (const auto& o : task_->scene_options()) found = found || o.name == name;
      if (!found)
        throw py::value_error("make_env('" + task_name + "'): unknown setting '" + std::string(py::str(key)) +
                              "' (scene settings of " + task_->title() + ": " + (known.empty() ? "none" : known) + ")");
      options[name] = scene_option_text(value);
    }
    scene_ = task_->scene(variant_, options);
    env_ = scene_.environment();
    scorer_ = scene_.scorer();
    metrics_ = task_->metrics();
    max_steps_ = max_steps ? *max_steps : task_->budget("paper").max_steps;
    if (max_steps_ < 1) throw py::value_error("max_episode_steps: expected at least 1, got " + std::to_string(max_steps_));
    const std::string reward_metric = task_->success_metric().empty() ? task_->chart_metric() : task_->success_metric();
    reward_metric_ = metric_index(metrics_, reward_metric);
    obs_.resize(static_cast<size_t>(env_->observation_size()));
    values_.assign(metrics_.size(), 0.0);
    std::vector<double> low(static_cast<size_t>(env_->action_size())), high(low.size());
    env_->action_range(low.data(), high.data());
    action_space_ = std::make_shared<Box>(low, high);
    const double inf = std::numeric_limits<double>::infinity();
    observation_space_ = std::make_shared<Box>(std::vector<double>(obs_.size(), -inf), std::vector<double>(obs_.size(), inf));
  }

  py::tuple reset(std::optional<uint64_t> seed, std::optional<py::dict> options) {
    check_open("reset");
    if (seed) {
      base_seed_ = *seed;
      episode_ = 0;
      np_random_ = py::module_::import("numpy").attr("random").attr("default_rng")(*seed);
    }
    // The first episode after seed S is the one `fist evaluate --starts 1 --runs 1 --seed S` runs.
    const uint64_t episode_seed = episode_ == 0 ? base_seed_ : derive_seed(base_seed_, episode_);
    ++episode_;
    std::vector<double> start;
    if (options && options->contains("start")) {
      const auto s = checked_array<double>((*options)["start"], "reset: options['start']", {env_->start_size()});
      start.assign(s.data(), s.data() + s.size());
    } else {
      const auto starts = scene_.starts(task_->protocols().front().name, Dataset{}, 1, episode_seed);
      start = starts.at(0);
    }
    if (options)
      for (const auto& [key, value] : *options)
        if (std::string(py::str(key)) != "start")
          throw py::value_error("reset: unknown option '" + std::string(py::str(key)) + "' (expected 'start')");
    {
      py::gil_scoped_release release;
      env_->seed_episode(derive_seed(episode_seed ^ 0x656e76ull, 0));  // as the evaluation seeds episode 0
      env_->reset_to(start.data());
      env_->observation(obs_.data());
      scorer_->begin(*env_, obs_.data());
    }
    steps_ = 0;
    ended_ = false;
    std::fill(values_.begin(), values_.end(), 0.0);
    scorer_->finish(0, max_steps_, values_.data());
    py::dict info;
    info["seed"] = episode_seed;
    info["start"] = py::array_t<double>(static_cast<py::ssize_t>(start.size()), start.data());
    return py::make_tuple(observation_array(), info);
  }

  py::tuple step(py::handle action_value) {
    check_open("step");
    if (steps_ < 0) throw py::value_error("step: call reset() first");
    if (ended_) throw py::value_error("step: the episode has ended (terminated or truncated); call reset()");
    const auto action = checked_array<double>(action_value, "step: action", {env_->action_size()});
    for (py::ssize_t i = 0; i < action.size(); ++i)
      if (!std::isfinite(action.data()[i]))
        throw py::value_error("step: action[" + std::to_string(i) + "] is " + std::to_string(action.data()[i]) +
                              ", expected a finite value");
    bool done = false;
    const double before = values_[reward_metric_];
    {
      py::gil_scoped_release release;
      env_->step(action.data());
      env_->observation(obs_.data());
      ++steps_;
      done = scorer_->after_step(*env_, obs_.data(), steps_);
      // The metrics as they would stand if the episode ended now (a maze's length is the steps so
      // far, not the cap a failed episode counts at the end).
      scorer_->finish(steps_, done ? max_steps_ : steps_, values_.data());
    }
    const bool truncated = !done && steps_ >= max_steps_;
    ended_ = done || truncated;
    py::dict metrics;
    for (size_t m = 0; m < metrics_.size(); ++m) metrics[py::str(metrics_[m].name)] = values_[m];
    py::dict info;
    info["steps"] = steps_;
    info["metrics"] = metrics;
    return py::make_tuple(observation_array(), values_[reward_metric_] - before, done, truncated, info);
  }

  py::array_t<double> observation_array() const {
    return py::array_t<double>(static_cast<py::ssize_t>(obs_.size()), obs_.data());
  }
  py::array_t<double> state() const {
    const auto s = env_->state();
    return py::array_t<double>(static_cast<py::ssize_t>(s.size()), s.data());
  }
  void set_state(py::handle value) {
    const auto expected = static_cast<int64_t>(env_->state().size());
    const auto s = checked_array<double>(value, "set_state: state", {expected});
    env_->set_state(std::vector<double>(s.data(), s.data() + s.size()));
    env_->observation(obs_.data());
  }

  // Gymnasium's render(): the frame as a (height, width, 3) uint8 array with render_mode
  // "rgb_array"; None without a render mode.
  py::object render() {
    check_open("render");
    if (!render_mode_) return py::none();
    py::array_t<uint8_t> frame(std::vector<py::ssize_t>{height_, width_, 3});
    uint8_t* rgb = frame.mutable_data();
    bool drawn = false;
    {
      py::gil_scoped_release release;
      drawn = env_->render(width_, height_, rgb);
    }
    if (!drawn) throw py::value_error("render: " + task_->title() + "'s environment cannot draw itself");
    return std::move(frame);
  }
  py::dict metadata() const {
    py::dict d;
    py::list modes;
    modes.append("rgb_array");
    d["render_modes"] = modes;
    d["render_fps"] = 1.0 / env_->step_seconds();
    return d;
  }
  py::object render_mode() const { return render_mode_ ? py::object(py::str(*render_mode_)) : py::none(); }

  std::shared_ptr<Box> action_space() const { return action_space_; }
  std::shared_ptr<Box> observation_space() const { return observation_space_; }
  // Gymnasium's np_random: a NumPy Generator, reseeded by reset(seed=...) (default_rng(seed)).
  py::object np_random() {
    if (np_random_.is_none()) np_random_ = py::module_::import("numpy").attr("random").attr("default_rng")();
    return np_random_;
  }
  void close() { closed_ = true; }
  bool closed() const { return closed_; }

  const Task& task() const { return *task_; }
  const std::string& variant() const { return variant_; }
  const Environment& env() const { return *env_; }
  int max_steps() const { return max_steps_; }
  int steps() const { return steps_; }
  std::vector<std::string> metric_names() const {
    std::vector<std::string> names;
    for (const auto& m : metrics_) names.push_back(m.name);
    return names;
  }
  std::string reward_metric() const { return metrics_[reward_metric_].name; }

 private:
  const Task* task_;
  std::string variant_;
  EvaluationScene scene_;
  std::unique_ptr<Environment> env_;
  std::unique_ptr<EpisodeScorer> scorer_;
  std::vector<MetricSpec> metrics_;
  size_t reward_metric_ = 0;
  int max_steps_ = 0;
  std::vector<double> obs_, values_;
  uint64_t base_seed_ = 0, episode_ = 0;
  int steps_ = -1;
  bool ended_ = false, closed_ = false;
  std::optional<std::string> render_mode_;
  int width_, height_;
  std::shared_ptr<Box> action_space_, observation_space_;
  py::object np_random_ = py::none();

  void check_open(const char* what) const {
    if (closed_) throw py::value_error(std::string(what) + ": the environment was closed");
  }
};

}  // namespace

void bind_environments(py::module_& m) {
  py::class_<Box, std::shared_ptr<Box>>(m, "Box",
                                        "A box-shaped space as gymnasium.spaces.Box describes one: shape, dtype (float64),\n"
                                        "low and high; contains(x), and sample() after seed(n).")
      .def_property_readonly("shape", &Box::shape)
      .def_property_readonly("dtype", [](const Box&) { return py::dtype::of<double>(); })
      .def_property_readonly("low", &Box::low)
      .def_property_readonly("high", &Box::high)
      .def("contains", &Box::contains, py::arg("x"), "Whether x is a vector of this shape within the bounds.")
      .def("__contains__", &Box::contains)
      .def("sample", &Box::sample, "A point of the box: uniform where bounded, normal where not.")
      .def("seed", &Box::seed, py::arg("seed"), "Seeds sample().")
      .def("__eq__", [](const Box& a, const Box& b) { return a == b; })
      .def("__repr__", &Box::repr);
  m.def(
      "tasks",
      [] {
        std::vector<std::string> names;
        for (const Task* t : tasks()) names.push_back(t->name());
        return names;
      },
      "The registered tasks' names (make_env, evaluate and reproduce take them).");
  m.def(
      "episode_steps", [](const std::string& task) { return find_task(task).budget("paper").max_steps; },
      py::arg("task"), "The task's episode cap (its paper budget's): make_env's default max_episode_steps.");
  m.def(
      "variants", [](const std::string& task) { return find_task(task).variants(); }, py::arg("task"),
      "A task's variants (PointMaze's and AntMaze's regions, the Kitchen's tasks), in report order.");
  py::class_<TaskEnvironment>(m, "Env",
                              "A task's environment and episode scorer with Gymnasium's calling convention.\n"
                              "Made by make_env(). Observations are float64 arrays (observation_size,).")
      .def("reset", &TaskEnvironment::reset, py::arg("seed") = py::none(), py::arg("options") = py::none(),
           "Starts an episode; returns (observation, info). With seed=S the start is the one\n"
           "`fist evaluate <task> --starts 1 --seed S` draws (the task's first protocol) and the\n"
           "environment's own noise is seeded as there; seed=None goes on to the next episode of the last\n"
           "seed's sequence (0 at first). options={'start': state} starts from a given start state\n"
           "(start_size values: PointMaze x, y, vx, vy). info holds 'seed' and 'start'.")
      .def("step", &TaskEnvironment::step, py::arg("action"),
           "Applies an action (action_size values, clipped to the valid range) for one control step; returns\n"
           "(observation, reward, terminated, truncated, info). terminated: the task's scorer ended the episode\n"
           "(a maze's goal reached, the Kitchen's sub-tasks done); truncated: max_episode_steps reached.\n"
           "reward: the step's increase of the task's reward metric (reward_metric: success for the mazes,\n"
           "sub-tasks completed in order for the Kitchen). info['metrics']: the episode's metrics so far.")
      .def("observation", &TaskEnvironment::observation_array, "The current observation.")
      .def("state", &TaskEnvironment::state, "The complete simulator state (enough to continue exactly from here).")
      .def("set_state", &TaskEnvironment::set_state, py::arg("state"), "Restores a state() taken earlier.")
      .def_property_readonly("observation_space", &TaskEnvironment::observation_space,
                             "The observations' Box: float64 (observation_size,), unbounded.")
      .def_property_readonly("action_space", &TaskEnvironment::action_space,
                             "The actions' Box: float64 (action_size,) within the range step() clips to ([-1, 1]).")
      .def_property_readonly("metadata", &TaskEnvironment::metadata,
                             "Gymnasium's metadata: render_modes (['rgb_array']) and render_fps (control steps per simulated second).")
      .def_property_readonly("render_mode", &TaskEnvironment::render_mode)
      .def("render", &TaskEnvironment::render,
           "With render_mode='rgb_array': the current state drawn by MuJoCo's renderer (offscreen, in software) as a\n"
           "(height, width, 3) uint8 array: the maze from above, the ant from behind, the kitchen beside the robot.\n"
           "None without a render mode.")
      .def_property_readonly("spec", [](const TaskEnvironment&) { return py::none(); },
                             "None: made by make_env, not by a registry.")
      .def_property_readonly("np_random", &TaskEnvironment::np_random,
                             "A NumPy Generator, reseeded by reset(seed=...) as Gymnasium seeds its own.")
      .def_property_readonly("unwrapped", [](py::object self) { return self; })
      .def("close", &TaskEnvironment::close, "Ends the environment: reset and step raise afterwards.")
      .def_property_readonly("closed", &TaskEnvironment::closed)
      .def_property_readonly("task", [](const TaskEnvironment& e) { return e.task().name(); })
      .def_property_readonly("variant", &TaskEnvironment::variant)
      .def_property_readonly("observation_size", [](const TaskEnvironment& e) { return e.env().observation_size(); })
      .def_property_readonly("action_size", [](const TaskEnvironment& e) { return e.env().action_size(); })
      .def_property_readonly("start_size", [](const TaskEnvironment& e) { return e.env().start_size(); })
      .def_property_readonly("max_episode_steps", &TaskEnvironment::max_steps)
      .def_property_readonly("elapsed_steps", &TaskEnvironment::steps)
      .def_property_readonly("metric_names", &TaskEnvironment::metric_names)
      .def_property_readonly("reward_metric", &TaskEnvironment::reward_metric)
      .def("__repr__", [](const TaskEnvironment& e) {
        return "<fist.Env " + e.task().name() + " " + e.variant() + ">";
      });
  m.def(
      "make_env",
      [](const std::string& task, std::optional<std::string> variant, std::optional<int> max_episode_steps,
         std::optional<std::string> render_mode, int width, int height, const py::kwargs& kwargs) {
        return std::make_unique<TaskEnvironment>(task, variant, max_episode_steps, render_mode, width, height, kwargs);
      },
      py::arg("task"), py::arg("variant") = py::none(), py::arg("max_episode_steps") = py::none(),
      py::arg("render_mode") = py::none(), py::arg("width") = 480, py::arg("height") = 480,
      "The environment of `task` (see tasks()) in `variant`'s scene (default: the first variant), episodes\n"
      "capped at max_episode_steps (default: the task's paper budget). Keyword arguments are the task's scene\n"
      "settings, as `fist evaluate <task> --help` lists them (PointMaze: layout=, target=). render_mode='rgb_array'\n"
      "makes render() return frames of width x height pixels.");
}

}  // namespace fist::python
