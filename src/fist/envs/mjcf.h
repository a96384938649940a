#pragma once
// Compiling a MuJoCo model from MJCF text generated in memory (the maze tasks build theirs from a
// layout), through MuJoCo's virtual file system, with errors that name the model.
#include <string>

struct mjModel_;

namespace fist {

// The compiled model (the caller owns it: mj_deleteModel); throws fist::Error naming `what` and
// MuJoCo's message when the text does not compile.
mjModel_* compile_mjcf(const std::string& xml, const std::string& what);

}  // namespace fist
