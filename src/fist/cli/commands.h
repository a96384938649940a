#pragma once
// The `fist` command table. Each command group lives in its own file (dataset_commands.cpp, ...;
// a task's own, `fist maze|antmaze|kitchen ...`, beside the task: tasks/<name>/<name>_commands.cpp)
// and takes the arguments after its name.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fist/experiments/results.h"

namespace fist::cli {

using Argv = std::vector<std::string>;

int maze_command(const Argv& argv);
int kitchen_command(const Argv& argv);
int antmaze_command(const Argv& argv);
int dataset_command(const Argv& argv);
int train_command(const Argv& argv);
int finetune_command(const Argv& argv);
int reproduce_command(const Argv& argv);
int evaluate_command(const Argv& argv);
int report_command(const Argv& argv);
int methods_command(const Argv& argv);
int export_command(const Argv& argv);

// `fist reproduce <task> argv...` and `fist evaluate <task> argv...` as functions, for the Python
// module: the results of every variant run, and the path of the eval.json written (nullopt after
// --help). They print and write what the commands do.
std::optional<std::vector<VariantResult>> reproduce(const Task& task, const Argv& argv);
std::optional<std::string> evaluate(const Task& task, const Argv& argv);

// Runs `fist argv...`; returns the process exit code. Errors are printed, never thrown.
int run(int argc, char** argv);
// Runs the command `args` (argv without the program name) and returns its exit code; fist::Error
// propagates (the Python module turns it into an exception).
int run_command(const Argv& args);

// Dispatches `argv[0]` among `subcommands` (name, summary, handler); prints a listing on --help.
struct Subcommand {
  std::string name;
  std::string summary;
  std::function<int(const Argv&)> handler;
};
int dispatch(const std::string& prefix, const std::vector<Subcommand>& subcommands, const Argv& argv);

}  // namespace fist::cli
