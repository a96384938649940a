// The `fist` executable: a thin layer over the library's command table.
#include <cstdio>

#include "fist/cli/commands.h"
#include "fist/common/error.h"
#include "fist/common/portable_kernels.h"

int main(int argc, char** argv) {
  try {
    // Here, not in the command table: the Python module runs commands in its own process.
    fist::restart_with_portable_kernels_if_asked(argc, argv);
  } catch (const fist::Error& e) {
    std::fprintf(stderr, "fist: error: %s\n", e.what());
    return 1;
  }
  return fist::cli::run(argc, argv);
}
