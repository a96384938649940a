#include "fist/cli/commands.h"
#include "fist/common/error.h"
namespace fist::cli {
int maze_command(const Argv&) { throw Error("fist maze: not built yet"); }
}
