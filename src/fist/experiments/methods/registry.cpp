// The registry of PointMaze methods: one line per method (see pointmaze_method.h).
#include "fist/common/error.h"
#include "fist/experiments/methods/methods.h"

namespace fist {

const std::vector<PointMazeMethod>& pointmaze_methods() {
  static const std::vector<PointMazeMethod> methods = {
      fist_method(),
      spirl_method(),
      spirl_prior_finetune_method(),
      bc_method(),
      goal_bc_method(),
      fist_euclidean_method(),
      spirl_closest_method(),
      spirl_h_steps_method(),
      fist_no_finetune_method(),
      fist_no_pretrain_method(),
      fist_oracle_method(),
      fist_reselect_method(5),
      fist_reselect_method(10),
      fist_one_shot_method(),
      fist_noisy_data_method(),
  };
  return methods;
}

const PointMazeMethod& pointmaze_method(const std::string& name) {
  std::string known;
  for (const auto& m : pointmaze_methods()) {
    if (m.name == name) return m;
    known += (known.empty() ? "" : ", ") + m.name;
  }
  throw Error("unknown method '" + name + "' (expected one of: " + known + ", or all)");
}

std::vector<std::string> parse_method_list(const std::string& list) {
  std::vector<std::string> names;
  if (list == "all") {
    for (const auto& m : pointmaze_methods()) names.push_back(m.name);
    return names;
  }
  size_t begin = 0;
  while (begin <= list.size()) {
    const size_t end = std::min(list.find(',', begin), list.size());
    const std::string name = list.substr(begin, end - begin);
    if (name.empty()) throw Error("--methods: empty name in '" + list + "'");
    pointmaze_method(name);  // checks it
    bool seen = false;
    for (const auto& n : names) seen = seen || n == name;
    if (!seen) names.push_back(name);
    begin = end + 1;
  }
  return names;
}

}  // namespace fist
