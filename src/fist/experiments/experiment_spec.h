#pragma once
// The experiment as a value: a reproduction's options and budget as JSON, every key checked on
// reading. `fist reproduce` builds it from its flags; its --jobs workers receive it as a file
// (<results dir>/experiment.json) instead of a command line rebuilt by hand; result.json embeds it.
#include <string>

#include "fist/experiments/reproduction.h"

namespace fist {

// The experiment of `o` on `task` (the worker's fields and the worker command left out).
std::string experiment_json(const Task& task, const ReproductionOptions& o);
// An experiment of `task` from JSON (experiment.json, or result.json's "experiment"); a missing key
// keeps ReproductionOptions' default. Throws fist::Error naming `source` and the key on an unknown
// key, a value of the wrong type or an experiment of another task.
ReproductionOptions experiment_from_json(const Task& task, const std::string& text, const std::string& source);

}  // namespace fist
