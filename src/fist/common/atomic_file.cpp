#include "fist/common/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fist/common/error.h"

namespace fist {
namespace fs = std::filesystem;

namespace {

// The pid of a "<name>.tmp.<pid>" file name, or 0 when the name is not one.
pid_t temporary_owner(const std::string& name) {
  const auto dot = name.rfind(".tmp.");
  if (dot == std::string::npos || dot == 0) return 0;
  const std::string digits = name.substr(dot + 5);
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return 0;
  return static_cast<pid_t>(std::stol(digits));
}

bool process_is_gone(pid_t pid) { return pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH; }

}  // namespace

std::string temporary_path_of(const std::string& path) { return path + ".tmp." + std::to_string(getpid()); }

namespace {

// Removes the stale temporaries in `directory`, of `only` when it is not empty.
int remove_stale(const std::string& directory, const std::string& only) {
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(directory.empty() ? "." : directory, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!only.empty() && name.rfind(only + ".tmp.", 0) != 0) continue;
    const pid_t owner = temporary_owner(name);
    if (owner == 0 || owner == getpid() || !process_is_gone(owner)) continue;
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec)) continue;
    if (fs::remove(it->path(), type_ec)) ++removed;
  }
  return removed;
}

}  // namespace

int remove_stale_temporaries(const std::string& directory) { return remove_stale(directory, ""); }

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw Error("cannot create directory '" + target.parent_path().string() + "': " + ec.message());
  }
  remove_stale(target.has_parent_path() ? target.parent_path().string() : ".", target.filename().string());
  const std::string tmp = temporary_path_of(path);
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error("cannot move '" + tmp + "' to '" + path + "': " + ec.message());
  }
}

void write_bytes_atomically(const std::string& path, const std::string& bytes) {
  write_atomically(path, [&](const std::string& tmp) {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) throw Error(path + ": cannot create '" + tmp + "' (" + std::strerror(errno) + ")");
    const auto fail = [&](const char* doing) {
      const int code = errno;
      ::close(fd);
      throw Error(path + ": " + doing + " failed (" + std::strerror(code) + "); the file was left as it was");
    };
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail("writing");
      if (n == 0) {
        errno = ENOSPC;
        fail("writing");
      }
      done += static_cast<size_t>(n);
    }
    // On the disk before the rename, so that a crash leaves the old file or the whole new one.
    if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) fail("flushing to the disk");
    if (::close(fd) != 0) {
      const int code = errno;
      throw Error(path + ": closing failed (" + std::strerror(code) + "); the file was left as it was");
    }
  });
}

void write_text_atomically(const std::string& path, const std::string& content) { write_bytes_atomically(path, content); }

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void check_writable_directory(const std::string& path, const std::string& what) {
  if (path.empty()) throw Error(what + ": an output directory is needed");
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_directory(path, ec))
    throw Error(what + " " + path + ": exists and is not a directory");
  fs::create_directories(path, ec);
  if (ec) throw Error(what + " " + path + ": cannot create the directory (" + ec.message() + ")");
  // Access checks miss read-only mounts: make a file.
  std::string probe = (fs::path(path) / ".fist-write-check.XXXXXX").string();
  const int fd = mkstemp(probe.data());
  if (fd < 0) throw Error(what + " " + path + ": cannot write in the directory (" + std::strerror(errno) + ")");
  ::close(fd);
  std::remove(probe.c_str());
}

}  // namespace fist
