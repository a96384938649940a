#include "fist/common/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "fist/common/test_support.h"

namespace fist {
namespace {

namespace fs = std::filesystem;

// The pid of a process that has ended (a child, reaped).
pid_t dead_pid() {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  return child;
}

void touch(const fs::path& path) { std::ofstream(path) << "partial"; }

}  // namespace

TEST(AtomicFile, AWriteRemovesItsTargetsTemporariesOfDeadProcessesOnlyAndLeavesNoneOfItsOwn) {
  const fs::path dir = test_dir("atomic_stale");
  const pid_t gone = dead_pid();
  const fs::path dead = dir / ("checkpoint.pt.tmp." + std::to_string(gone));
  const fs::path mine = dir / ("result.json.tmp." + std::to_string(getpid()));  // this process writing now
  const fs::path alive = dir / "checkpoint.pt.tmp.1";                             // init never ends
  const fs::path other_file = dir / ("model.pt.tmp." + std::to_string(gone));      // another target's
  const fs::path unrelated = dir / "notes.tmp.txt";
  for (const auto& p : {dead, mine, alive, other_file, unrelated}) touch(p);
  write_text_atomically((dir / "checkpoint.pt").string(), "new");
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(other_file));  // a write sweeps its own target's only
  EXPECT_TRUE(fs::exists(unrelated));
  EXPECT_EQ(read_text_file((dir / "checkpoint.pt").string()), "new");
  // A folder only fist writes is swept whole: the dead process's other temporary goes, the rest stay.
  EXPECT_EQ(remove_stale_temporaries(dir.string()), 1);
  EXPECT_FALSE(fs::exists(other_file));
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(unrelated));
}

TEST(AtomicFile, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  const fs::path dir = test_dir("atomic_failed");
  const std::string path = (dir / "result.json").string();
  write_text_atomically(path, "old");
  expect_error([&] { write_atomically(path, [](const std::string&) { throw Error("disk full"); }); }, {"disk full"});
  EXPECT_EQ(read_text_file(path), "old");
  EXPECT_FALSE(fs::exists(temporary_path_of(path)));
}

TEST(AtomicFile, AnOutputDirectoryIsCheckedBeforeTheWork) {
  const fs::path dir = test_dir("atomic_outputs");
  check_writable_directory((dir / "new" / "out").string(), "--out");
  EXPECT_TRUE(fs::is_directory(dir / "new" / "out"));
  EXPECT_TRUE(fs::is_empty(dir / "new" / "out"));  // the probe file is gone
  touch(dir / "a_file");
  expect_error([&] { check_writable_directory((dir / "a_file").string(), "--out"); },
               {"--out", "a_file", "not a directory"});
  expect_error([&] { check_writable_directory((dir / "a_file" / "below").string(), "--out"); },
               {"--out", "below", "cannot create the directory"});
  // Where nothing can be made, whoever runs it (root writes in any folder of a disk).
  expect_error([&] { check_writable_directory("/proc/fist-out", "--out"); }, {"--out", "/proc/fist-out", "cannot"});
}

}  // namespace fist
