#include "fist/cli/commands.h"
#include "fist/common/error.h"
namespace fist::cli {
int dataset_command(const Argv&) { throw Error("fist dataset: not built yet"); }
}
