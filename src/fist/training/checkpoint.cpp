#include "fist/training/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace fs = std::filesystem;

// ---- torch generator ----

torch::Tensor torch_cpu_rng_state() {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  return generator.get_state();
}

void set_torch_cpu_rng_state(const torch::Tensor& state) {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(state);
}

// ---- checkpoints ----

namespace {

torch::Tensor rng_words(const Rng::State& s) {
  std::vector<int64_t> words(4);
  std::memcpy(words.data(), s.s.data(), sizeof(uint64_t) * 4);
  words.push_back(s.has_spare ? 1 : 0);
  int64_t spare_bits;
  std::memcpy(&spare_bits, &s.spare, sizeof spare_bits);
  words.push_back(spare_bits);
  return torch::tensor(words, torch::TensorOptions().dtype(torch::kInt64));
}

Rng::State rng_from_words(const torch::Tensor& t, const std::string& path) {
  if (!t.defined() || t.dim() != 1 || t.numel() != 6 || t.scalar_type() != torch::kInt64)
    throw Error(path + ": checkpoint holds a malformed sampler RNG state");
  const auto c = t.contiguous();
  const int64_t* w = c.data_ptr<int64_t>();
  Rng::State s{};
  std::memcpy(s.s.data(), w, sizeof(uint64_t) * 4);
  s.has_spare = w[4] != 0;
  std::memcpy(&s.spare, &w[5], sizeof s.spare);
  return s;
}

// The first line of a libtorch message, without the C++ backtrace it carries.
std::string first_line(const std::exception& e) {
  const auto* c10_error = dynamic_cast<const c10::Error*>(&e);
  std::string text = c10_error ? c10_error->what_without_backtrace() : e.what();
  const auto end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

torch::serialize::InputArchive open_archive(const std::string& path, const std::string& what) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(path + ": no such " + what);
  if (fs::is_directory(status)) {
    const fs::path inside = fs::path(path) / (what == "checkpoint" ? "checkpoint.pt" : "model.pt");
    throw Error(path + ": is a directory, not a " + what +
                (fs::exists(inside) ? " (the " + what + " in it is " + inside.string() + ")" : std::string()));
  }
  if (!fs::is_regular_file(status)) throw Error(path + ": is not a regular file, not a " + what);
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read " + what + " (not a file written by fist?): " + first_line(e));
  }
  return archive;
}

// The archive's bytes, made in memory: libtorch's file writer throws from its destructor when a
// write fails (a full disk ends the process), so the file is written by checked writes instead.
std::string archive_bytes(torch::serialize::OutputArchive& archive) {
  std::string bytes;
  archive.save_to([&bytes](const void* data, size_t size) {
    bytes.append(static_cast<const char*>(data), size);
    return size;
  });
  return bytes;
}

std::string read_string(torch::serialize::InputArchive& archive, const std::string& key, const std::string& path) {
  c10::IValue value;
  if (!archive.try_read(key, value) || !value.isString())
    throw Error(path + ": missing entry '" + key + "' (not a file written by fist?)");
  return value.toStringRef();
}

}  // namespace

void save_checkpoint(const std::string& path, const torch::nn::Module& model,
                     const torch::optim::Optimizer& optimizer, TrainerState state) {
  if (!state.torch_rng.defined()) state.torch_rng = torch_cpu_rng_state();
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model_archive, optimizer_archive;
  model.save(model_archive);
  optimizer.save(optimizer_archive);
  archive.write("model", model_archive);
  archive.write("optimizer", optimizer_archive);
  archive.write("step", torch::tensor({state.step}, torch::TensorOptions().dtype(torch::kInt64)));
  archive.write("sampler_rng", rng_words(state.rng));
  archive.write("torch_rng", state.torch_rng);
  archive.write("extra", c10::IValue(state.extra_json));
  archive.write("kind", c10::IValue(std::string("fist_checkpoint")));
  write_bytes_atomically(path, archive_bytes(archive));
}

TrainerState load_checkpoint(const std::string& path, torch::nn::Module& model, torch::optim::Optimizer& optimizer) {
  auto archive = open_archive(path, "checkpoint");
  if (read_string(archive, "kind", path) != "fist_checkpoint") throw Error(path + ": not a fist training checkpoint");
  TrainerState state;
  try {
    torch::serialize::InputArchive model_archive, optimizer_archive;
    archive.read("model", model_archive);
    archive.read("optimizer", optimizer_archive);
    model.load(model_archive);
    optimizer.load(optimizer_archive);
    torch::Tensor step, rng;
    archive.read("step", step);
    archive.read("sampler_rng", rng);
    archive.read("torch_rng", state.torch_rng);
    state.step = step.item<int64_t>();
    state.rng = rng_from_words(rng, path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": checkpoint does not match this model and optimiser: " + first_line(e));
  }
  state.extra_json = read_string(archive, "extra", path);
  return state;
}

// ---- model files ----

void save_model_file(const std::string& path, const std::string& kind, const std::string& config_json,
                     const std::string& info_json, const torch::nn::Module& model) {
  torch::serialize::OutputArchive archive, weights;
  model.save(weights);
  archive.write("kind", c10::IValue(kind));
  archive.write("config", c10::IValue(config_json));
  archive.write("info", c10::IValue(info_json));
  archive.write("model", weights);
  write_bytes_atomically(path, archive_bytes(archive));
}

ModelFile open_model_file(const std::string& path, const std::string& expected_kind) {
  auto archive = open_archive(path, "model file");
  ModelFile file;
  file.kind = read_string(archive, "kind", path);
  if (file.kind != expected_kind)
    throw Error(path + ": holds a " + file.kind + ", expected a " + expected_kind);
  file.config_json = read_string(archive, "config", path);
  file.info_json = read_string(archive, "info", path);
  try {
    archive.read("model", file.weights);
  } catch (const std::exception& e) {
    throw Error(path + ": no weights in model file: " + first_line(e));
  }
  return file;
}

void load_model_weights(ModelFile& file, const std::string& path, torch::nn::Module& model) {
  try {
    model.load(file.weights);
  } catch (const std::exception& e) {
    throw Error(path + ": weights do not match the model config stored with them: " + first_line(e));
  }
}

// ---- run directory ----

RunPaths::RunPaths(const std::string& out_dir)
    : dir(out_dir),
      config((fs::path(out_dir) / "config.json").string()),
      log((fs::path(out_dir) / "log.jsonl").string()),
      checkpoint((fs::path(out_dir) / "checkpoint.pt").string()),
      model((fs::path(out_dir) / "model.pt").string()),
      result((fs::path(out_dir) / "result.json").string()) {
  if (out_dir.empty()) throw Error("training needs an output directory");
}

namespace {

using Json = nlohmann::json;

void list_differences(const Json& a, const Json& b, const std::string& prefix, std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      const auto other = b.find(it.key());
      if (other == b.end())
        out.push_back(prefix + it.key() + " (only in the existing run)");
      else
        list_differences(*it, *other, prefix + it.key() + ".", out);
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) out.push_back(prefix + it.key() + " (only in this run)");
    return;
  }
  if (a != b) {
    std::string key = prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1);
    out.push_back(key + ": " + a.dump() + " in the existing run, " + b.dump() + " now");
  }
}

Json comparable(Json j) {
  if (j.is_object()) {
    j.erase("threads");
    j.erase("progress");
    j.erase("code");  // which build started the run: a record, not a setting
    // The initial model is identified by its fingerprint; its path may be spelled differently.
    if (j.contains("inputs") && j["inputs"].is_object()) j["inputs"].erase("init_model");
  }
  return j;
}

}  // namespace

RunStart prepare_run_directory(const RunPaths& paths, const std::string& config_json) {
  const Json wanted = comparable(Json::parse(config_json));
  // What a run killed mid-write left (a checkpoint's or model's temporary) goes, so that it does
  // not keep a full disk full.
  if (fs::is_directory(paths.dir)) remove_stale_temporaries(paths.dir);
  if (fs::exists(paths.config)) {
    Json existing;
    try {
      existing = comparable(Json::parse(read_text_file(paths.config)));
    } catch (const nlohmann::json::exception& e) {
      throw Error(paths.config + ": unreadable (" + e.what() + "); delete '" + paths.dir + "' to start over");
    }
    if (existing != wanted) {
      std::vector<std::string> diffs;
      list_differences(existing, wanted, "", diffs);
      std::string listed;
      for (size_t i = 0; i < diffs.size() && i < 6; ++i) listed += (i ? "; " : "") + diffs[i];
      if (diffs.size() > 6) listed += "; ...";
      throw Error("output directory '" + paths.dir + "' holds a run with different settings (" + listed +
                  "); delete it or choose another output directory");
    }
    if (fs::exists(paths.model) && fs::exists(paths.result)) return RunStart::Cached;
    if (fs::exists(paths.checkpoint)) return RunStart::Resume;
    return RunStart::Fresh;
  }
  for (const auto* p : {&paths.checkpoint, &paths.model})
    if (fs::exists(*p))
      throw Error("output directory '" + paths.dir + "' holds " + fs::path(*p).filename().string() +
                  " but no config.json; delete it or choose another output directory");
  write_text_atomically(paths.config, config_json);
  return RunStart::Fresh;
}

JsonlLog::JsonlLog(const std::string& path, int64_t keep_through_step) : path_(path) {
  std::string kept;
  if (keep_through_step >= 0 && fs::exists(path)) {
    std::istringstream in(read_text_file(path));
    std::string line;
    while (std::getline(in, line)) {
      try {
        const Json j = Json::parse(line);
        if (j.contains("step") && j["step"].is_number() && j["step"].get<int64_t>() <= keep_through_step)
          kept += line + "\n";
      } catch (const nlohmann::json::exception&) {
        // a line cut short by a kill: dropped
      }
    }
  }
  write_text_atomically(path, kept);
  out_.open(path, std::ios::app | std::ios::binary);
  if (!out_) throw Error("cannot open '" + path + "' for appending");
}

void JsonlLog::write(const std::string& json_object) {
  out_ << json_object << '\n';
  out_.flush();
  if (!out_) throw Error("failed writing '" + path_ + "'");
}

// ---- fingerprints and checks ----

namespace {

struct Hasher {
  uint64_t h = 0x243f6a8885a308d3ULL;
  void add(uint64_t x) {
    h ^= x + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
  }
  void add(const std::vector<double>& values) {
    add(values.size());
    for (double v : values) {
      uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      add(bits);
    }
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

}  // namespace

std::string dataset_fingerprint(const Dataset& data) {
  Hasher h;
  h.add(static_cast<uint64_t>(data.observations.rows));
  h.add(static_cast<uint64_t>(data.observations.cols));
  h.add(static_cast<uint64_t>(data.actions.cols));
  h.add(data.observations.values);
  h.add(data.actions.values);
  for (size_t i = 0; i < data.terminals.size(); ++i)
    if (data.terminals[i] || (i < data.timeouts.size() && data.timeouts[i])) h.add(i * 4 + data.terminals[i]);
  return h.hex();
}

std::string file_fingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read file '" + path + "'");
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) {
      h ^= static_cast<unsigned char>(buffer[static_cast<size_t>(i)]);
      h *= 0x100000001b3ULL;
    }
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void check_finite_losses(const std::vector<std::pair<std::string, double>>& values, int64_t step,
                         const std::string& what) {
  auto check = [&](const std::pair<std::string, double>& v) {
    if (!std::isfinite(v.second))
      throw Error(what + ": loss term '" + v.first + "' became " + (std::isnan(v.second) ? "NaN" : "Inf") +
                  " at step " + std::to_string(step) +
                  "; training stopped (the last checkpoint written before it is kept)");
  };
  for (const auto& v : values)
    if (v.first != "total") check(v);
  for (const auto& v : values)
    if (v.first == "total") check(v);
}

bool all_finite(const torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (const auto& p : module.parameters())
    if (!torch::isfinite(p).all().item<bool>()) return false;
  for (const auto& b : module.buffers())
    if (b.is_floating_point() && !torch::isfinite(b).all().item<bool>()) return false;
  return true;
}

void clear_gradients(const std::vector<torch::Tensor>& parameters) {
  for (auto p : parameters) p.mutable_grad() = torch::Tensor();
}

// ---- loop bookkeeping ----

void LoopBookkeeping::accumulate(const std::vector<std::pair<std::string, double>>& values) {
  latest = values;
  for (const auto& [name, value] : values) {
    auto it = std::find_if(sums.begin(), sums.end(), [&](const auto& s) { return s.first == name; });
    if (it == sums.end())
      sums.emplace_back(name, value);
    else
      it->second += value;
  }
  ++count;
}

std::vector<std::pair<std::string, double>> LoopBookkeeping::finish_interval() {
  std::vector<std::pair<std::string, double>> means;
  if (count == 0) return means;
  last_train.clear();
  for (const auto& [name, sum] : sums) {
    means.emplace_back(name, sum / static_cast<double>(count));
    last_train[name] = means.back().second;
  }
  sums.clear();
  count = 0;
  return means;
}

std::map<std::string, double> LoopBookkeeping::final_metrics() const {
  std::map<std::string, double> out = last_train;
  for (const auto& [k, v] : last_validation) out[k] = v;
  return out;
}

std::string LoopBookkeeping::to_json(double elapsed_total) const {
  nlohmann::ordered_json j;
  j["elapsed"] = elapsed_total;
  j["count"] = count;
  auto pairs = nlohmann::ordered_json::array();
  for (const auto& [k, v] : sums) pairs.push_back({k, v});
  j["sums"] = pairs;
  j["last_train"] = last_train;
  j["last_validation"] = last_validation;
  return j.dump();
}

LoopBookkeeping LoopBookkeeping::from_json(const std::string& text, int64_t step, const std::string& source) {
  LoopBookkeeping b;
  b.step = step;
  try {
    const auto j = nlohmann::json::parse(text);
    b.elapsed_before = j.at("elapsed").get<double>();
    b.count = j.at("count").get<int64_t>();
    for (const auto& p : j.at("sums")) b.sums.emplace_back(p.at(0).get<std::string>(), p.at(1).get<double>());
    b.last_train = j.at("last_train").get<std::map<std::string, double>>();
    b.last_validation = j.at("last_validation").get<std::map<std::string, double>>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": malformed trainer state in checkpoint: " + e.what());
  }
  return b;
}

LoopTimer::LoopTimer(const LoopBookkeeping& book, int64_t total_steps, int64_t batch_size, const std::string& label,
                     bool progress, const std::string& unit)
    : elapsed_before_(book.elapsed_before),
      first_step_(book.step),
      total_steps_(total_steps),
      batch_size_(batch_size),
      session_start_(Clock::now()),
      interval_start_(session_start_),
      last_progress_(session_start_),
      interval_first_step_(book.step),
      unit_(unit),
      progress_(book.step > 0 ? label + " (resumed at step " + std::to_string(book.step) + ")" : label,
                total_steps - book.step, "steps", progress && total_steps > book.step) {}

double LoopTimer::elapsed() const {
  return elapsed_before_ + std::chrono::duration<double>(Clock::now() - session_start_).count();
}

double LoopTimer::windows_per_second(int64_t step) {
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - interval_start_).count();
  const double rate =
      seconds > 0 ? static_cast<double>((step - interval_first_step_) * batch_size_) / seconds : 0.0;
  interval_start_ = now;
  interval_first_step_ = step;
  return rate;
}

std::string LoopTimer::extra(int64_t step, const LoopBookkeeping& book) const {
  std::string s = "step " + std::to_string(step) + "/" + std::to_string(total_steps_);
  char buf[64];
  for (const auto& [name, value] : book.latest) {
    std::snprintf(buf, sizeof buf, "  %s %.4g", name.c_str(), value);
    s += buf;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - session_start_).count();
  if (seconds > 0 && step > first_step_) {
    std::snprintf(buf, sizeof buf, "  %.0f %s/s", static_cast<double>((step - first_step_) * batch_size_) / seconds,
                  unit_.c_str());
    s += buf;
  }
  return s;
}

TrainingResult cached_training_result(const RunPaths& paths) {
  auto result = training_result_from_json(read_text_file(paths.result), paths.result);
  result.from_cache = true;
  result.model_path = paths.model;
  return result;
}

TrainingResult training_result_at(int64_t steps, const LoopTimer& timer, const LoopBookkeeping& book) {
  TrainingResult r;
  r.steps = steps;
  r.wall_seconds = timer.elapsed();
  r.final_metrics = book.final_metrics();
  return r;
}

void LoopTimer::tick(int64_t step, const LoopBookkeeping& book) {
  const auto now = Clock::now();
  if (step < total_steps_ && std::chrono::duration<double>(now - last_progress_).count() < 0.25) return;
  last_progress_ = now;
  const std::string line = extra(step, book);
  progress_.tick(step - first_step_, line);
}

void LoopTimer::finish(const LoopBookkeeping& book) { progress_.finish(extra(book.step, book)); }

}  // namespace fist
