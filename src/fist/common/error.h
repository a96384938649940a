#pragma once
// User-facing errors: every message names the file, key or value at fault and what was expected.
#include <stdexcept>
#include <string>

namespace fist {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A command line that cannot run as given (an unknown option, a malformed or conflicting value):
// the command-line tool exits 2 for it, as getopt-style tools do, and 1 for any other Error.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& message) : Error(message) {}
};

}  // namespace fist
