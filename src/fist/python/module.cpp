// fist._fist, the compiled part of the `fist` Python package (package/__init__.py re-exports it):
// the library's datasets, environments, policies and commands from Python (docs/python.md).
#include <pybind11/pybind11.h>

#include "fist/common/build_info.h"
#include "fist/common/rng.h"
#include "fist/python/bindings.h"

PYBIND11_MODULE(_fist, m) {
  m.doc() =
      "fist: hierarchical few-shot imitation with skill transition models (FIST), from Python.\n\n"
      "Datasets as dicts of NumPy arrays (read_dataset, write_dataset, split_episodes), environments of\n"
      "every task with Gymnasium's reset/step convention (make_env), the trained FIST policy (Policy),\n"
      "the exported networks (SkillNetworks), and the command line's training, fine-tuning, evaluation\n"
      "and reproduction as functions (train_skills, train_distance, finetune, evaluate, reproduce, command).";
  // The release and, built from a git checkout, its commit: as `fist --version` prints it.
  m.attr("__version__") = fist::build_info().version;
  m.def("derive_seed", &fist::derive_seed, pybind11::arg("base"), pybind11::arg("stream"),
        "The seed of sub-stream `stream` of `base`: the evaluation seeds episode e's policy with\n"
        "derive_seed(seed, e), e counting start-major (start * runs + run).");
  fist::python::bind_errors(m);
  fist::python::bind_datasets(m);
  fist::python::bind_environments(m);
  fist::python::bind_networks(m);
  fist::python::bind_policy(m);
  fist::python::bind_commands(m);
}
