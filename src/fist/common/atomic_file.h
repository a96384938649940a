#pragma once
// Atomic file replacement: write to a temporary beside the target, then rename over it, so a
// killed job never leaves a half-written result where a finished one is expected.
#include <functional>
#include <string>

namespace fist {

// Calls `write(temporary_path)`, then renames the temporary to `path`. Creates missing parent
// directories. On an exception the temporary is removed and the exception propagates.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Writes text content atomically.
void write_text_atomically(const std::string& path, const std::string& content);

std::string read_text_file(const std::string& path);

}  // namespace fist
