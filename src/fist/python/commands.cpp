// The command line's work as Python functions: fist.command(...) runs any `fist` command line,
// and train_skills / train_distance / finetune / evaluate / reproduce / report take the same
// settings as keyword arguments or a dict (the flags' names with '_' for '-'). Progress lines go
// to stderr as on the command line; errors raise fist.Error with the command line's message.
// reproduce and evaluate return their results as dicts (result.json's and eval.json's contents).
#include <pybind11/stl.h>

#include <cstdio>

#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/python/bindings.h"
#include "fist/tasks/registry.h"

namespace fist::python {

namespace {

int run_argv(const cli::Argv& argv) {
  int code = 0;
  {
    py::gil_scoped_release release;
    code = cli::run_command(argv);
    std::fflush(stdout);
  }
  if (code != 0) {
    std::string line = "fist";
    for (const auto& a : argv) line += " " + a;
    throw Error("'" + line + "' exited with status " + std::to_string(code));
  }
  return code;
}

std::string setting_text(const py::handle& value) {
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::hasattr(value, "__fspath__")) return path_text(value);
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    std::string joined;
    for (const auto& item : value) joined += (joined.empty() ? "" : ",") + setting_text(item);
    return joined;
  }
  return py::str(value);
}

// {"steps": 100, "out_dir": "x", "quiet": True} -> --steps 100 --out-dir x --quiet. False and
// None leave a setting out (its default).
cli::Argv settings_argv(const py::object& settings, const py::kwargs& kwargs) {
  py::dict all;
  if (!settings.is_none()) {
    if (!py::isinstance<py::dict>(settings))
      throw py::value_error("settings: expected a dict of the command's settings, got a " +
                            std::string(py::str(py::type::handle_of(settings).attr("__name__"))));
    for (const auto& [k, v] : settings.cast<py::dict>()) all[k] = v;
  }
  for (const auto& [k, v] : kwargs) all[k] = v;
  cli::Argv argv;
  for (const auto& [key, value] : all) {
    std::string name = py::str(key);
    while (!name.empty() && name.back() == '_') name.pop_back();  // from_ for --from (a Python keyword)
    for (char& c : name)
      if (c == '_') c = '-';
    if (value.is_none()) continue;
    if (py::isinstance<py::bool_>(value)) {
      if (value.cast<bool>()) argv.push_back("--" + name);
      continue;
    }
    argv.push_back("--" + name);
    argv.push_back(setting_text(value));
  }
  return argv;
}

py::object parsed_json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

cli::Argv joined(cli::Argv head, const cli::Argv& tail) {
  head.insert(head.end(), tail.begin(), tail.end());
  return head;
}

}  // namespace

void bind_commands(py::module_& m) {
  m.def(
      "command",
      [](const py::args& args) {
        cli::Argv argv;
        for (const auto& a : args) argv.push_back(setting_text(a));
        return run_argv(argv);
      },
      "Runs a `fist` command line in this process: command('train', 'skills', '--data', 'd.h5', ...).\n"
      "Returns 0; an error raises fist.Error with the command line's message. `fist --help` lists commands.");
  const char* settings_doc =
      "Settings are the command's flags as keyword arguments or a dict (settings=), '_' for '-':\n"
      "numbers and paths as values, True for a flag, lists joined by commas, None or False left out.\n"
      "Returns 0; an error raises fist.Error.";
  // The commands without a task word: Python name, the command line's words, what it does.
  struct Fixed {
    const char* name;
    cli::Argv words;
    const char* what;
  };
  const std::vector<Fixed> fixed = {
      {"train_skills", {"train", "skills"}, "pretrains the skill model (data=, out=, steps=, ...)"},
      {"train_distance", {"train", "distance"}, "trains the contrastive distance (data=, out=, ...)"},
      {"finetune", {"finetune"}, "fine-tunes a skill model on demos (from_=..., or settings={'from': ...}, demos=, out=)"},
  };
  for (const Fixed& f : fixed) {
    std::string line;
    for (const auto& w : f.words) line += (line.empty() ? "" : " ") + w;
    m.def(
        f.name,
        [words = f.words](const py::object& settings, const py::kwargs& kw) {
          return run_argv(joined(words, settings_argv(settings, kw)));
        },
        py::arg("settings") = py::none(), ("`fist " + line + "`: " + f.what + ".\n" + settings_doc).c_str());
  }
  m.def(
      "report",
      [](const std::string& task, const py::object& settings, const py::kwargs& kw) {
        return run_argv(joined({"report", task}, settings_argv(settings, kw)));
      },
      py::arg("task"), py::arg("settings") = py::none(),
      (std::string("`fist report <task>`: the results page of a task's reproduction (see tasks()).\n") + settings_doc)
          .c_str());
  m.def(
      "reproduce",
      [](const std::string& task, const py::object& settings, const py::kwargs& kw) -> py::object {
        const Task& t = find_task(task);
        const cli::Argv argv = settings_argv(settings, kw);
        std::optional<std::vector<VariantResult>> results;
        {
          py::gil_scoped_release release;
          results = cli::reproduce(t, argv);
          std::fflush(stdout);
        }
        if (!results) return py::none();  // help=True
        py::dict out;
        for (const auto& r : *results) out[py::str(r.variant)] = parsed_json(result_json(r));
        return out;
      },
      py::arg("task"), py::arg("settings") = py::none(),
      "`fist reproduce <task>`: the paper's experiment on a task (see tasks()), with the command line's settings as\n"
      "keyword arguments or a dict (settings=), '_' for '-'. Returns {variant: results}, each as its result.json\n"
      "holds them: r['left']['methods']['fist']['seeds'][0]['random']['success']['mean'], across seeds under\n"
      "['across_seeds'][protocol][metric]. None with help=True; an error raises fist.Error.");
  m.def(
      "evaluate",
      [](const std::string& task, const py::object& settings, const py::kwargs& kw) -> py::object {
        const Task& t = find_task(task);
        const cli::Argv argv = settings_argv(settings, kw);
        std::optional<std::string> written;
        {
          py::gil_scoped_release release;
          written = cli::evaluate(t, argv);
          std::fflush(stdout);
        }
        if (!written) return py::none();
        return parsed_json(read_text_file(*written));
      },
      py::arg("task"), py::arg("settings") = py::none(),
      "`fist evaluate <task>`: evaluates an agent on a task (see tasks()), with the command line's settings as\n"
      "keyword arguments or a dict (settings=), '_' for '-'. Returns eval.json's contents as a dict (each\n"
      "metric's mean and spread, every episode). None with help=True; an error raises fist.Error.");
}

}  // namespace fist::python
