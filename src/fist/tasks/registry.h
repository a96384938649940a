#pragma once
// The tasks `fist reproduce`, `fist evaluate` and `fist report` offer.
#include <string>
#include <vector>

#include "fist/experiments/task.h"

namespace fist {

const std::vector<const Task*>& tasks();
// Throws fist::Error listing the known tasks when `name` is not one.
const Task& find_task(const std::string& name);

}  // namespace fist
