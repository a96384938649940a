// The `fist` executable: a thin layer over the library's command table.
#include "fist/cli/commands.h"

int main(int argc, char** argv) { return fist::cli::run(argc, argv); }
