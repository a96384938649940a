#include "benchmarks.h"
#include "fist/common/error.h"
namespace fist::bench {
int maze_step_benchmark(const cli::Argv&) { throw Error("not built yet"); }
}
