#include "fist/common/file_lock.h"

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "fist/common/test_support.h"

namespace fist {
namespace {

// Another process locking `path` with util-linux's flock(1): a child of this one must exec, or it
// would share (and keep) this process's own lock.
pid_t start_flock(const std::string& path, bool wait) {
  const pid_t child = ::fork();
  if (child == 0) {
    if (wait)
      ::execlp("flock", "flock", path.c_str(), "true", static_cast<char*>(nullptr));
    else
      ::execlp("flock", "flock", "-n", path.c_str(), "true", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return child;
}

int exit_status(pid_t child) {
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Whether another process can take the lock now, without waiting.
bool another_process_can_lock(const std::string& path) { return exit_status(start_flock(path, false)) == 0; }

TEST(FileLock, KeepsOtherProcessesOutWhileHeld) {
  const std::string path = test_path("held.lock");
  std::optional<FileLock> lock(std::in_place, path);
  EXPECT_FALSE(another_process_can_lock(path));
  lock.reset();
  EXPECT_TRUE(another_process_can_lock(path));
}

// Whether process `pid` is blocked waiting for a lock: the kernel lists such a waiter in
// /proc/locks as "N: -> FLOCK ADVISORY WRITE <pid> ...".
bool waits_for_a_lock(pid_t pid) {
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    std::istringstream fields(line);
    std::string index, arrow, kind, mode, access, owner;
    fields >> index >> arrow >> kind >> mode >> access >> owner;
    if (arrow == "->" && owner == std::to_string(pid)) return true;
  }
  return false;
}

TEST(FileLock, AnotherProcessWaitsUntilItIsReleased) {
  const std::string path = test_path("wait.lock");
  std::optional<FileLock> lock(std::in_place, path);
  const pid_t child = start_flock(path, true);
  // The other process is seen blocked on the lock (not merely slow to start: on a loaded machine a
  // fixed sleep cannot tell the two apart), and it has not gone past it.
  bool waiting = false;
  for (int i = 0; i < 2000 && !waiting; ++i) {
    waiting = waits_for_a_lock(child);
    if (!waiting) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  int status = 0;
  EXPECT_TRUE(waiting) << "the other process never waited for the held lock";
  EXPECT_EQ(::waitpid(child, &status, WNOHANG), 0) << "the other process took a held lock";
  lock.reset();
  EXPECT_EQ(exit_status(child), 0);
}

TEST(FileLock, CreatesMissingFoldersAndNamesAFileItCannotCreate) {
  const std::string nested = test_path("a/b/c.lock");
  { const FileLock lock(nested); }
  EXPECT_TRUE(std::filesystem::exists(nested));
  const std::string file = test_path("plain_file");
  std::ofstream(file) << "x";
  expect_error([&] { const FileLock lock(file + "/x.lock"); }, {file + "/x.lock"});
}

}  // namespace
}  // namespace fist
