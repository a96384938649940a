// fist.Policy: the trained FIST policy (the same FistPolicy the evaluation runs) inside the
// caller's own loop. act() reads a float64 C-contiguous observation in place, writes into `out`
// when given, and runs with the GIL released; the policy itself allocates nothing per step.
// A NaN or infinite observation raises: the networks would turn it into an action of NaNs (or an
// arbitrary nearest demo state), which a robot must never be sent; the check costs S comparisons.
#include <pybind11/stl.h>

#include <cmath>
#include <memory>

#include "fist/agents/pooled_demos.h"
#include "fist/agents/load_networks.h"
#include "fist/common/error.h"
#include "fist/runtime/policy_bundle.h"
#include "fist/python/bindings.h"

namespace fist::python {

namespace {

class PythonPolicy {
 public:
  PythonPolicy(const py::object& skills, const py::object& demos, const py::object& distance_model,
               const std::string& lookup, int64_t lookup_dims, const py::object& horizon, int reselect, bool mean_z,
               bool half_weights, int64_t max_batch) {
    if (lookup != "learned" && lookup != "euclidean")
      throw py::value_error("lookup: expected 'learned' or 'euclidean', got '" + lookup + "'");
    FistPolicyOptions o;
    o.distance = lookup == "learned" ? LookupDistance::Learned : LookupDistance::Euclidean;
    if (o.distance == LookupDistance::Learned && distance_model.is_none())
      throw py::value_error("lookup='learned' needs distance_model= (a distance model.pt), or use lookup='euclidean'");
    if (lookup_dims != 0 && o.distance != LookupDistance::Euclidean)
      throw py::value_error("lookup_dims needs lookup='euclidean'");
    o.lookup_dims = lookup_dims;
    o.horizon = horizon.is_none() ? 0 : horizon.cast<int64_t>();
    if (!horizon.is_none() && o.horizon < 1)
      throw py::value_error("horizon: expected at least 1 (or None: the model's own), got " + std::to_string(o.horizon));
    o.reselect_every = reselect;
    o.sample_z = !mean_z;
    o.half_precision_weights = half_weights;
    o.max_batch = max_batch;
    const Dataset demo_data = dataset_argument(demos, "demos");
    const std::string demos_name = py::isinstance<py::dict>(demos) ? "the demos dict" : "the demos " + path_text(demos);
    const std::string skills_path = path_text(skills);
    const std::string distance_path =
        o.distance == LookupDistance::Learned ? path_text(distance_model) : std::string();
    py::gil_scoped_release release;
    FistNetworks networks = load_fist_networks(skills_path, distance_path);
    if (demo_data.observation_dim() != networks.state_dim)
      throw Error(demos_name + " hold observations of " + std::to_string(demo_data.observation_dim()) +
                  " values, the skill model " + skills_path + " reads " + std::to_string(networks.state_dim) +
                  " (demos of another task?)");
    policy_ = std::make_unique<FistPolicy>(std::move(networks), pooled_demos(demo_data), o);
  }

  // A policy bundle (fist export policy), read by the torch-free runtime's loader.
  PythonPolicy(const std::string& bundle, int64_t max_batch) {
    if (max_batch < 1) throw py::value_error("max_batch: expected at least 1, got " + std::to_string(max_batch));
    py::gil_scoped_release release;
    policy_ = load_bundle_policy(bundle, max_batch);
  }

  void reset(uint64_t seed, int64_t slot) {
    if (slot < 0 || slot >= policy_->max_batch())
      throw py::value_error("reset: slot " + std::to_string(slot) + " outside 0.." +
                            std::to_string(policy_->max_batch() - 1));
    policy_->reset(slot, seed);
  }

  py::array_t<double> act(py::handle observation, const py::object& out) {
    const auto obs = checked_array<double>(observation, "act: observation", {policy_->state_dim()});
    check_finite(obs.data(), policy_->state_dim(), "act: observation");
    auto action = output(out, {policy_->action_dim()}, "act: out");
    double* a = action.mutable_data();
    {
      py::gil_scoped_release release;
      policy_->act(obs.data(), a);
    }
    return action;
  }

  py::array_t<double> act_batch(py::handle observations, const py::object& out) {
    const auto obs = checked_array<double>(observations, "act_batch: observations", {-1, policy_->state_dim()});
    const int64_t n = obs.shape(0);
    check_finite(obs.data(), n * policy_->state_dim(), "act_batch: observations");
    if (n < 1 || n > policy_->max_batch())
      throw py::value_error("act_batch: observations: " + std::to_string(n) + " rows, expected 1.." +
                            std::to_string(policy_->max_batch()) + " (the policy's max_batch)");
    auto actions = output(out, {n, policy_->action_dim()}, "act_batch: out");
    double* a = actions.mutable_data();
    {
      py::gil_scoped_release release;
      policy_->act_batch(n, obs.data(), a);
    }
    return actions;
  }

  const FistPolicy& policy() const { return *policy_; }

 private:
  void check_finite(const double* values, int64_t count, const std::string& name) const {
    for (int64_t i = 0; i < count; ++i)
      if (!std::isfinite(values[i])) {
        const int64_t S = policy_->state_dim();
        throw py::value_error(name + ": value " + std::to_string(values[i]) + " at " +
                              (count > S ? "row " + std::to_string(i / S) + ", " : std::string()) + "index " +
                              std::to_string(i % S) + " is not finite");
      }
  }

  // The caller's `out` (float64, C-contiguous, writable, of `shape`), or a new array.
  static py::array_t<double> output(const py::object& out, const std::vector<int64_t>& shape,
                                    const std::string& name) {
    if (out.is_none()) {
      std::vector<py::ssize_t> dims(shape.begin(), shape.end());
      return py::array_t<double>(dims);
    }
    // Written in place, so never converted: it must already be the array the action goes to.
    bool ok = py::isinstance<py::array>(out);
    if (ok) {
      const auto a = py::reinterpret_borrow<py::array>(out);
      ok = a.dtype().is(py::dtype::of<double>()) && a.writeable() && (a.flags() & py::array::c_style) &&
           a.ndim() == static_cast<py::ssize_t>(shape.size());
      for (size_t i = 0; ok && i < shape.size(); ++i) ok = a.shape(static_cast<py::ssize_t>(i)) == shape[i];
    }
    if (!ok) throw py::value_error(name + ": expected a writable C-contiguous float64 array of shape " + shape_text(shape));
    return py::reinterpret_borrow<py::array_t<double>>(out);
  }

  std::unique_ptr<FistPolicy> policy_;
};

}  // namespace

void bind_policy(py::module_& m) {
  py::class_<PythonPolicy>(
      m, "Policy",
      "The semi-parametric FIST policy: every step, the demo state nearest to the observation (learned\n"
      "distance or Euclidean), the demo state `horizon` steps after it as the target, a skill z from the\n"
      "inverse model q(z | s, target) (sampled, or its mean with mean_z), and the decoder's action.\n\n"
      "skills: a fine-tuned skill model.pt; demos: the demonstrations (a dataset file or a dict as\n"
      "read_dataset returns); distance_model: the distance model.pt for lookup='learned'. Up to max_batch\n"
      "environments are served at once, one slot each (act_batch). horizon: the look-ahead H (None: the H\n"
      "the skills were trained on; another value is refused). A NaN or infinite observation raises ValueError.")
      .def(py::init<const py::object&, const py::object&, const py::object&, const std::string&, int64_t, const py::object&, int,
                    bool, bool, int64_t>(),
           py::arg("skills"), py::arg("demos"), py::arg("distance_model") = py::none(), py::arg("lookup") = "learned",
           py::arg("lookup_dims") = 0, py::arg("horizon") = py::none(), py::arg("reselect") = 1, py::arg("mean_z") = false,
           py::arg("half_weights") = false, py::arg("max_batch") = 1)
      .def_static(
          "load",
          [](const py::object& path, int64_t max_batch) {
            return std::make_unique<PythonPolicy>(path_text(path), max_batch);
          },
          py::arg("path"), py::arg("max_batch") = 1,
          "The policy of a policy bundle (`fist export policy ... --out policy.safetensors`): the same\n"
          "networks, demo states and settings the C++ runtime (fist::load_policy) runs, giving the same actions.")
      .def("reset", &PythonPolicy::reset, py::arg("seed") = 0, py::arg("slot") = 0,
           "Starts a new episode in `slot`: z is re-selected at the next step and its sampling reseeded.")
      .def("act", &PythonPolicy::act, py::arg("observation"), py::arg("out") = py::none(),
           "One control step of slot 0: observation (S,) -> action (A,) float64. A float64 C-contiguous\n"
           "observation is read in place; with out= (a float64 (A,) array) the action is written there.")
      .def("act_batch", &PythonPolicy::act_batch, py::arg("observations"), py::arg("out") = py::none(),
           "One control step of slots 0..N-1: observations (N, S) -> actions (N, A), N <= max_batch.")
      .def_property_readonly("state_dim", [](const PythonPolicy& p) { return p.policy().state_dim(); })
      .def_property_readonly("action_dim", [](const PythonPolicy& p) { return p.policy().action_dim(); })
      .def_property_readonly("max_batch", [](const PythonPolicy& p) { return p.policy().max_batch(); })
      .def_property_readonly("horizon", [](const PythonPolicy& p) { return p.policy().options().horizon; })
      .def_property_readonly("demo_states", [](const PythonPolicy& p) { return p.policy().demo_state_count(); });
}

}  // namespace fist::python
