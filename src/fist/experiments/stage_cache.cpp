#include "fist/experiments/stage_cache.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/file_lock.h"
#include "fist/common/fingerprint.h"

namespace fist {
namespace fs = std::filesystem;

bool cached_file_stage(const std::string& stamp, const std::string& output, const std::string& settings_json,
                       const std::function<void()>& produce, bool progress) {
  const nlohmann::json settings = nlohmann::json::parse(settings_json);
  // Processes that need the same file make it once (the seeds of `fist reproduce --jobs`).
  const FileLock lock(stamp + ".lock", progress ? "waiting for another process making " + output : "");
  if (fs::exists(stamp) && fs::exists(output)) {
    try {
      if (nlohmann::json::parse(read_text_file(stamp)) == settings) return true;
    } catch (const nlohmann::json::exception&) {
    }
  }
  produce();
  write_text_atomically(stamp, settings.dump(2) + "\n");
  return false;
}

std::string keyed_dir(const std::string& base, const std::string& settings_json, const std::string& parent) {
  nlohmann::json settings = nlohmann::json::parse(settings_json);
  settings.erase("threads");
  settings.erase("progress");
  // FNV-1a from a basis of its own (the standard one less its last digit), kept: it names every
  // cached stage of existing work directories.
  const std::string text = settings.dump() + "|" + parent;
  return base + "-" + hex64(fnv1a(text.data(), text.size(), 1469598103934665603ull)).substr(0, 8);
}

}  // namespace fist
