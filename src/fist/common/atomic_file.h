#pragma once
// Atomic file replacement: write to a temporary beside the target, then rename over it, so a
// killed job never leaves a half-written result where a finished one is expected. A write that
// fails (a full disk, a quota) is a fist::Error naming the file; its temporary is removed and the
// file it was to replace is left as it was.
#include <functional>
#include <string>

namespace fist {

// Calls `write(temporary_path)`, then renames the temporary to `path`. Creates missing parent
// directories, and first removes the temporaries of `path` that processes now dead left behind
// (killed mid-write, they would keep a full disk full). On an exception the temporary is removed
// and the exception propagates.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Writes `bytes` atomically with checked writes, flushed to the disk before the rename.
void write_bytes_atomically(const std::string& path, const std::string& bytes);

// Writes text content atomically (write_bytes_atomically).
void write_text_atomically(const std::string& path, const std::string& content);

// The temporary write_atomically writes `path` through: "<path>.tmp.<pid>".
std::string temporary_path_of(const std::string& path);

// Removes the "<name>.tmp.<pid>" files in `directory` whose process no longer runs on this host;
// returns how many. Those of live processes (another run writing there now) are left alone. Meant
// for folders only fist writes (a training run's, the data's shards): in a folder of the user's,
// another program's file of that form would go too, so write_atomically sweeps its own target's.
int remove_stale_temporaries(const std::string& directory);

std::string read_text_file(const std::string& path);

// Creates directory `path` if missing and checks that files can be made in it, so that a command
// refuses an output it cannot write before its work, not after. Throws fist::Error naming `what`
// (the option, e.g. "--out") and the path.
void check_writable_directory(const std::string& path, const std::string& what);

}  // namespace fist
