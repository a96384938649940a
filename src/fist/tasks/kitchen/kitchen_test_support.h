#pragma once
// The Kitchen model for the tests (include from *_test.cpp files only: it needs GoogleTest):
// FIST_KITCHEN_MODEL_DIR, else the shared copy beside the repository; tests that need it skip,
// naming the setting, when neither holds it (and fail instead under CI=true).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "fist/tasks/kitchen/kitchen.h"

namespace fist {

inline std::string kitchen_folder() {
  namespace fs = std::filesystem;
  std::vector<std::string> candidates;
  if (const char* dir = std::getenv(KitchenModel::kFolderVariable); dir && *dir) candidates.push_back(dir);
  candidates.push_back(FIST_SOURCE_DIR "/../shared/assets/d4rl_kitchen");
  for (const auto& c : candidates)
    if (fs::is_regular_file(fs::path(c) / KitchenModel::kModelFile)) return c;
  return "";
}

// One compiled model for every test (compiling takes about a second).
inline std::shared_ptr<const KitchenModel> shared_kitchen_model() {
  static const std::shared_ptr<const KitchenModel> model = [] {
    const std::string folder = kitchen_folder();
    return folder.empty() ? nullptr : std::make_shared<const KitchenModel>(folder);
  }();
  return model;
}

// Whether a test that cannot run must fail instead of skipping: under CI (CI=true, as CI services
// and .ci/run set it), where a skipped test would let the run pass without it.
inline bool skips_fail() {
  const char* ci = std::getenv("CI");
  return ci && (std::string(ci) == "true" || std::string(ci) == "1");
}

#define KITCHEN_MODEL_OR_SKIP(name)                                                                          \
  const auto name = ::fist::shared_kitchen_model();                                                          \
  if (!name && ::fist::skips_fail())                                                                         \
    GTEST_FAIL() << "the D4RL kitchen model was not found and CI=true does not let Kitchen tests skip: set " \
                    "FIST_KITCHEN_MODEL_DIR to a folder in D4RL's d4rl/kitchen/ layout";                     \
  if (!name) GTEST_SKIP() << "the D4RL kitchen model was not found: set FIST_KITCHEN_MODEL_DIR to "           \
                             "a folder in D4RL's d4rl/kitchen/ layout"

}  // namespace fist
