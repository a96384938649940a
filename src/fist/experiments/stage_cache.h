#pragma once
// The reproduction's stage cache: a stage's output is reused only when the settings that produced
// it are the same. A file stage keeps its settings in a stamp beside the output; a training stage
// lives in a directory named by a hash of its settings and of what it starts from.
#include <functional>
#include <string>

namespace fist {

// Runs `produce` unless `stamp` already records `settings_json` (and `output` exists). The stamp is
// written after the output, so a killed stage is simply redone. Returns whether it was cached.
// With `progress`, a line says when it waits for another process making the same file.
bool cached_file_stage(const std::string& stamp, const std::string& output, const std::string& settings_json,
                       const std::function<void()>& produce,
                       bool progress = true);

// <base>-<8 hex digits of a hash of the settings and `parent`>. Settings that do not change the
// result (threads, progress lines) are left out of the hash.
std::string keyed_dir(const std::string& base, const std::string& settings_json, const std::string& parent = "");

}  // namespace fist
