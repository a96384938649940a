#include "fist/cli/commands.h"

#include <cstdio>
#include <exception>

#include "fist/common/build_info.h"
#include "fist/common/error.h"

namespace fist::cli {

int dispatch(const std::string& prefix, const std::vector<Subcommand>& subcommands, const Argv& argv) {
  auto listing = [&]() {
    std::printf("usage: %s <command> [options]\n\ncommands:\n", prefix.c_str());
    for (const auto& s : subcommands) std::printf("  %-10s %s\n", s.name.c_str(), s.summary.c_str());
    std::printf("\nRun '%s <command> --help' for the options of each.\n", prefix.c_str());
  };
  if (argv.empty()) {
    listing();
    return 2;
  }
  if (argv[0] == "--help" || argv[0] == "-h" || argv[0] == "help") {
    listing();
    return 0;
  }
  for (const auto& s : subcommands)
    if (s.name == argv[0]) return s.handler(Argv(argv.begin() + 1, argv.end()));
  throw UsageError("unknown command '" + prefix + " " + argv[0] + "' (run '" + prefix + " --help')");
}

static int version_command(const Argv&) {
  const BuildInfo& b = build_info();
  std::printf("fist %s\nbuild type: %s\nBLAS: %s\nCPU: %s\nkernel settings: %s\n", b.version.c_str(),
              b.build_type.c_str(), b.blas.c_str(), b.cpu.c_str(), b.kernels.c_str());
  return 0;
}

int run_command(const Argv& args) {
  static const std::vector<Subcommand> top = {
      {"maze", "PointMaze: layouts, offline data, demonstrations, pictures", maze_command},
      {"antmaze", "AntMaze: the goal-reaching controller, offline data and demonstrations", antmaze_command},
      {"kitchen", "Kitchen: the scripted expert, its data and demonstrations", kitchen_command},
      {"dataset", "inspect D4RL / Minari dataset files", dataset_command},
      {"train", "train the skill model or the contrastive distance", train_command},
      {"finetune", "fine-tune a pretrained skill model on demonstrations", finetune_command},
      {"evaluate", "evaluate a trained agent with the paper's protocol", evaluate_command},
      {"reproduce", "reproduce the paper's experiments end to end", reproduce_command},
      {"export", "a trained policy as one file for the torch-free runtime (C++, Python)", export_command},
      {"report", "the results page of a reproduction (markdown and a bar chart)", report_command},
      {"methods", "every method with its origin and what it is (docs/methods.md)", methods_command},
      {"version", "print the version", version_command},
  };
  if (!args.empty() && (args[0] == "--version" || args[0] == "-V")) return version_command(args);
  return dispatch("fist", top, args);
}

int run(int argc, char** argv) {
  try {
    return run_command(Argv(argv + 1, argv + argc));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "fist: error: %s\n", e.what());
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "fist: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fist: internal error: %s\n", e.what());
    return 3;
  }
}

}  // namespace fist::cli
