#include "fist/training/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cstring>
#include <mutex>
#include <vector>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/models/model_file.h"

namespace fist {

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
  if (read_archive_string(archive, "kind", path) != "fist_checkpoint") throw Error(path + ": not a fist training checkpoint");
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
    throw Error(path + ": checkpoint does not match this model and optimiser: " + torch_error_line(e));
  }
  state.extra_json = read_archive_string(archive, "extra", path);
  return state;
}

}  // namespace fist
