// `fist dataset ...`: inspecting D4RL / Minari dataset files.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "fist/cli/args.h"
#include "fist/cli/commands.h"
#include "fist/common/error.h"
#include "fist/data/dataset_summary.h"
#include "fist/data/hdf5_io.h"

namespace fist::cli {
namespace {

int dataset_info_command(const Argv& argv) {
  Args args("fist dataset info FILE [--split-jumps D] [--json] [--no-infos]",
            "Loads a D4RL or Minari HDF5 file and prints its size, episodes and per-dimension statistics.");
  args.positional("FILE", "a D4RL .hdf5 file, a Minari main_data.hdf5, or a Minari dataset directory")
      .option("split-jumps", "0",
              "also end an episode where consecutive (x, y) positions (the first two observation values) jump "
              "by more than this distance; 0 trusts the terminals/timeouts flags alone")
      .flag("json", "print a JSON object instead of text")
      .flag("no-infos", "do not load infos/* (faster; needed when infos hold non-numeric data)");
  if (!args.parse(argv)) return 0;

  const double jump = args.number("split-jumps");
  if (!(jump >= 0) || !std::isfinite(jump))
    throw Error("option '--split-jumps' expects a distance >= 0, got '" + args.str("split-jumps") + "'");

  const std::string path = args.str("FILE");
  ReadOptions read_options;
  read_options.load_infos = !args.is_set("no-infos");
  const Dataset data = read_dataset(path, read_options);

  EpisodeSplitOptions split;
  split.position_jump = jump;
  const std::vector<Episode> episodes = split_episodes(data, split);

  if (args.is_set("json")) {
    nlohmann::json summary = dataset_summary_json(path, data, episodes);
    summary["split_jumps"] = jump;
    std::printf("%s\n", summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  } else {
    std::fputs(describe_dataset(path, data, episodes).c_str(), stdout);
    if (jump > 0) std::printf("\n(episodes also split where (x, y) jumps by more than %g)\n", jump);
  }
  return 0;
}

}  // namespace

int dataset_command(const Argv& argv) {
  return dispatch("fist dataset",
                  {{"info", "print size, episodes and statistics of a D4RL / Minari file", dataset_info_command}},
                  argv);
}

}  // namespace fist::cli
