#pragma once
// User-facing errors: every message names the file, key or value at fault and what was expected.
#include <stdexcept>
#include <string>

namespace fist {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace fist
