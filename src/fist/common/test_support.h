#pragma once
// Helpers for the tests (include from *_test.cpp files only: it needs GoogleTest).
#include <gtest/gtest.h>

#include <exception>
#include <initializer_list>
#include <string>
#include <utility>

#include "fist/common/error.h"

namespace fist {

// Expects `f()` to throw fist::Error whose message contains every one of `parts` (the file, key
// or value at fault and what was expected). Fails, at the caller's line and showing the actual
// message, when a part is missing, when another exception type is thrown or when nothing is.
template <typename F>
void expect_error(F&& f, std::initializer_list<std::string> parts, const char* file = __builtin_FILE(),
                  int line = __builtin_LINE()) {
  try {
    std::forward<F>(f)();
  } catch (const Error& e) {
    const std::string message = e.what();
    for (const std::string& part : parts)
      if (message.find(part) == std::string::npos)
        ADD_FAILURE_AT(file, line) << "the error message lacks \"" << part << "\"\n  message: " << message;
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE_AT(file, line) << "expected fist::Error, got another exception: " << e.what();
    return;
  } catch (...) {
    ADD_FAILURE_AT(file, line) << "expected fist::Error, got an exception not derived from std::exception";
    return;
  }
  ADD_FAILURE_AT(file, line) << "expected fist::Error, nothing was thrown";
}

}  // namespace fist
