#pragma once
// An exclusive lock between processes, and between threads (each lock opens the file anew), held
// for an object's life (flock on a lock file): two runs that need the same cached stage, such as
// the seeds of `fist reproduce --jobs`, train it once, the second waiting for the first and then
// reading its result. The kernel drops the lock when
// the holder exits, killed or not, so a stale lock file never blocks a rerun.
#include <string>

namespace fist {

class FileLock {
 public:
  // Creates `path` if missing and waits until this process holds it. `waiting_message`, when not
  // empty, is printed to stderr once if another process holds it now. Throws fist::Error naming
  // the file when it cannot be created or locked.
  explicit FileLock(const std::string& path, const std::string& waiting_message = "");
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace fist
