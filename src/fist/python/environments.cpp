// fist.make_env: any registered task's environment and episode scorer with Gymnasium's calling
// convention (reset(seed=..., options=...) -> (obs, info); step(action) -> (obs, reward,
// terminated, truncated, info)), without depending on Gymnasium.
#include <pybind11/stl.h>

#include <cmath>
#include <map>
#include <memory>
#include <optional>

#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/python/bindings.h"
#include "fist/tasks/registry.h"

namespace fist::python {

namespace {

class TaskEnvironment {
 public:
  TaskEnvironment(const std::string& task_name, std::optional<std::string> variant, std::optional<int> max_steps,
                  const py::kwargs& scene_kwargs)
      : task_(&find_task(task_name)) {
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
      options[name] = py::isinstance<py::str>(value) || !py::hasattr(value, "__fspath__")
                          ? std::string(py::str(value))
                          : path_text(value);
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
  }

  py::tuple reset(std::optional<uint64_t> seed, std::optional<py::dict> options) {
    if (seed) {
      base_seed_ = *seed;
      episode_ = 0;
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
      scorer_->finish(steps_, max_steps_, values_.data());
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
  bool ended_ = false;
};

}  // namespace

void bind_environments(py::module_& m) {
  m.def(
      "tasks",
      [] {
        std::vector<std::string> names;
        for (const Task* t : tasks()) names.push_back(t->name());
        return names;
      },
      "The registered tasks' names (make_env, evaluate and reproduce take them).");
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
         const py::kwargs& kwargs) { return std::make_unique<TaskEnvironment>(task, variant, max_episode_steps, kwargs); },
      py::arg("task"), py::arg("variant") = py::none(), py::arg("max_episode_steps") = py::none(),
      "The environment of `task` (see tasks()) in `variant`'s scene (default: the first variant), episodes\n"
      "capped at max_episode_steps (default: the task's paper budget). Keyword arguments are the task's scene\n"
      "settings, as `fist evaluate <task> --help` lists them (PointMaze: layout=, target=).");
}

}  // namespace fist::python
