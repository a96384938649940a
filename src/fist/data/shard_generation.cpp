#include "fist/data/shard_generation.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/data/hdf5_io.h"

namespace fist {

namespace fs = std::filesystem;

ShardRun generate_shards(const ShardPlan& plan, const ShardMaker& make) {
  if (plan.workers < 1) throw Error(plan.label + ": workers must be >= 1, got " + std::to_string(plan.workers));
  const fs::path shard_dir = fs::path(plan.dir) / "shards";
  fs::create_directories(shard_dir);
  const nlohmann::json settings = nlohmann::json::parse(plan.settings_json);
  const std::string settings_path = (shard_dir / "settings.json").string();
  if (fs::exists(settings_path)) {
    const nlohmann::json old = nlohmann::json::parse(read_text_file(settings_path));
    if (old != settings)
      throw Error(plan.label + ": " + shard_dir.string() + " holds shards made with other settings (" + old.dump() +
                  "); remove the folder or use another --out");
  } else {
    write_text_atomically(settings_path, settings.dump(2) + "\n");
  }

  remove_stale_temporaries(shard_dir.string());  // shards a killed run was writing
  ShardRun run;
  if (!plan.units.empty() && plan.units.size() != plan.names.size())
    throw Error(plan.label + ": " + std::to_string(plan.units.size()) + " unit counts for " +
                std::to_string(plan.names.size()) + " shards");
  std::vector<size_t> missing;
  int64_t total_units = 0;
  for (size_t k = 0; k < plan.names.size(); ++k) {
    run.paths.push_back((shard_dir / (plan.names[k] + ".h5")).string());
    if (fs::exists(run.paths.back())) continue;
    missing.push_back(k);
    total_units += plan.units.empty() ? 1 : plan.units[k];
  }
  run.kept = static_cast<int>(plan.names.size() - missing.size());
  run.made = static_cast<int>(missing.size());

  std::atomic<size_t> next{0};
  std::atomic<int64_t> done_units{0};
  std::atomic<int> finished_workers{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const std::function<void()> count = [&done_units] { ++done_units; };
  const auto work = [&]() {
    struct Finish {
      std::atomic<int>& n;
      ~Finish() { ++n; }
    } finish{finished_workers};
    try {
      for (;;) {
        const size_t k = next.fetch_add(1);
        if (k >= missing.size()) return;
        const Dataset shard = make(missing[k], count);
        WriteOptions w;
        w.gzip = plan.gzip;
        write_d4rl(run.paths[missing[k]], shard, w);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = missing.size();  // the others stop after their shard
    }
  };
  {
    Progress progress(plan.label, total_units, plan.unit, plan.progress);
    std::vector<std::thread> threads;
    const int n = std::min<int>(plan.workers, static_cast<int>(std::max<size_t>(missing.size(), 1)));
    for (int i = 0; i < n; ++i) threads.emplace_back(work);
    while (finished_workers < n) {
      progress.tick(done_units);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    for (auto& t : threads) t.join();
    progress.finish();
  }
  if (failure) std::rethrow_exception(failure);
  return run;
}

}  // namespace fist
