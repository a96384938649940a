// fist.SkillNetworks: the exported networks of a trained skill model (and distance), as the
// control loop runs them (float32, BatchNorm folded), callable on NumPy batches. For checking a
// model against one's own code (docs/python.md shows the same networks rebuilt in PyTorch).
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "fist/agents/load_networks.h"
#include "fist/common/error.h"
#include "fist/python/bindings.h"

namespace fist::python {

namespace {

class SkillNetworks {
 public:
  SkillNetworks(const py::object& skills, const py::object& distance_model) {
    const std::string skills_path = path_text(skills);
    const std::string distance_path = distance_model.is_none() ? std::string() : path_text(distance_model);
    py::gil_scoped_release release;
    nets_ = load_fist_networks(skills_path, distance_path);
  }

  // `net` on rows [N, input_dim] given as `parts` (each [N, width_k], concatenated).
  py::array_t<float> run(const DenseNetwork& net, const char* what,
                         const std::vector<std::pair<const char*, std::pair<py::handle, int64_t>>>& parts) const {
    if (net.empty()) throw py::value_error(std::string(what) + ": the model file holds no such network");
    std::vector<CArray<float>> arrays;
    int64_t rows = -1;
    for (const auto& [name, given] : parts) {
      arrays.push_back(checked_array<float>(given.first, std::string(what) + ": " + name, {rows, given.second}));
      rows = arrays.back().shape(0);
    }
    int64_t width = 0;
    for (const auto& [name, given] : parts) width += given.second;
    std::vector<float> in(static_cast<size_t>(rows * width));
    int64_t offset = 0;
    for (size_t k = 0; k < arrays.size(); ++k) {
      const int64_t w = parts[k].second.second;
      for (int64_t r = 0; r < rows; ++r)
        std::copy_n(arrays[k].data() + r * w, w, in.data() + r * width + offset);
      offset += w;
    }
    py::array_t<float> out(std::vector<py::ssize_t>{rows, net.output_dim()});
    std::vector<float> scratch(static_cast<size_t>(net.scratch_floats(std::max<int64_t>(rows, 1))));
    float* y = out.mutable_data();
    {
      py::gil_scoped_release release;
      if (rows > 0) net.forward(in.data(), rows, y, scratch.data());
    }
    return out;
  }

  // (mu, log sigma) of a Gaussian head's output [N, 2Z], log sigma clamped as the policy does.
  py::tuple gaussian(const py::array_t<float>& out) const {
    const int64_t rows = out.shape(0), z = nets_.latent_dim;
    py::array_t<float> mu(std::vector<py::ssize_t>{rows, z}), log_sigma(std::vector<py::ssize_t>{rows, z});
    for (int64_t r = 0; r < rows; ++r)
      for (int64_t k = 0; k < z; ++k) {
        mu.mutable_data()[r * z + k] = out.data()[r * 2 * z + k];
        log_sigma.mutable_data()[r * z + k] =
            std::clamp(out.data()[r * 2 * z + z + k], nets_.log_sigma_min, nets_.log_sigma_max);
      }
    return py::make_tuple(mu, log_sigma);
  }

  const FistNetworks& nets() const { return nets_; }

 private:
  FistNetworks nets_;
};

}  // namespace

void bind_networks(py::module_& m) {
  py::class_<SkillNetworks>(
      m, "SkillNetworks",
      "The networks of a trained skill model (model.pt of `fist train skills` or `fist finetune`) and, when\n"
      "given, of a distance model, as the control loop runs them: float32, BatchNorm folded into the linear\n"
      "layer before it. Inputs are (N, ...) arrays; outputs are float32.")
      .def(py::init<const py::object&, const py::object&>(), py::arg("skills"), py::arg("distance_model") = py::none())
      .def(
          "decode",
          [](const SkillNetworks& s, py::handle states, py::handle z) {
            const auto& n = s.nets();
            return s.run(n.decoder, "decode", {{"states", {states, n.state_dim}}, {"z", {z, n.latent_dim}}});
          },
          py::arg("states"), py::arg("z"), "The skill decoder pi(a | s, z): states (N, S), z (N, Z) -> actions (N, A).")
      .def(
          "inverse",
          [](const SkillNetworks& s, py::handle states, py::handle targets) {
            const auto& n = s.nets();
            const int64_t goal = n.goal_dim > 0 ? n.goal_dim : n.state_dim;
            return s.gaussian(
                s.run(n.inverse, "inverse", {{"states", {states, n.state_dim}}, {"targets", {targets, goal}}}));
          },
          py::arg("states"), py::arg("targets"),
          "The inverse skill model q(z | s_t, s_t+H): states (N, S) and targets (N, goal_dim) -> (mu, log_sigma),\n"
          "each (N, Z), log_sigma clamped to the model's range.")
      .def(
          "prior",
          [](const SkillNetworks& s, py::handle states) {
            const auto& n = s.nets();
            return s.gaussian(s.run(n.state_prior, "prior", {{"states", {states, n.state_dim}}}));
          },
          py::arg("states"), "SPiRL's skill prior p(z | s_t): states (N, S) -> (mu, log_sigma), each (N, Z).")
      .def(
          "embed",
          [](const SkillNetworks& s, py::handle states) {
            const auto& n = s.nets();
            return s.run(n.distance_encoder, "embed", {{"states", {states, n.state_dim}}});
          },
          py::arg("states"), "The distance's encoder h(s): states (N, S) -> (N, E); distances are ||h(s) - h(s')||^2.")
      .def_property_readonly("state_dim", [](const SkillNetworks& s) { return s.nets().state_dim; })
      .def_property_readonly("action_dim", [](const SkillNetworks& s) { return s.nets().action_dim; })
      .def_property_readonly("latent_dim", [](const SkillNetworks& s) { return s.nets().latent_dim; })
      .def_property_readonly("goal_dim", [](const SkillNetworks& s) {
        return s.nets().goal_dim > 0 ? s.nets().goal_dim : s.nets().state_dim;
      });
}

}  // namespace fist::python
