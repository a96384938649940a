#pragma once
// Helpers for the tests (include from *_test.cpp files only: it needs GoogleTest).
#include <gtest/gtest.h>

#include <unistd.h>

#include <exception>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <system_error>
#include <utility>

#include "fist/common/error.h"

namespace fist {

// This process's folder for test files, <temp>/fist-test-<pid>: two test runs on one machine (or
// the processes of one ctest -j run) never share a path, and the folder is removed when the
// process exits.
inline const std::filesystem::path& test_root() {
  struct Root {
    std::filesystem::path path = std::filesystem::path(testing::TempDir()) / ("fist-test-" + std::to_string(::getpid()));
    ~Root() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Root root;
  return root.path;
}

// A path for a test's file or folder `name` in test_root(), nothing there yet (removed if present).
inline std::string test_path(const std::string& name) {
  const std::filesystem::path path = test_root() / name;
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
  std::filesystem::create_directories(path.parent_path(), ec);
  return path.string();
}

// An empty folder `name` in test_root().
inline std::string test_dir(const std::string& name) {
  const std::string path = test_path(name);
  std::filesystem::create_directories(path);
  return path;
}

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
