#pragma once
// Model files (model.pt): a TorchScript-readable archive of the weights plus the model config and
// what else a loader needs (horizon, training steps), so that a file names everything about its
// model; and the archive helpers the training checkpoints share.
#include <torch/torch.h>

#include <exception>
#include <string>

namespace fist {

// Writes `kind` ("skill_model", "distance_model"), `config_json` (the model config), `info_json`
// (anything else: horizon, training steps) and the module's parameters and buffers, atomically.
void save_model_file(const std::string& path, const std::string& kind, const std::string& config_json,
                     const std::string& info_json, const torch::nn::Module& model);

struct ModelFile {
  std::string kind, config_json, info_json;
  torch::serialize::InputArchive weights;  // pass to Module::load
};
// Opens a model file; throws fist::Error naming the file when it is missing, unreadable, or of
// another kind than `expected_kind`.
ModelFile open_model_file(const std::string& path, const std::string& expected_kind);
// Loads weights into `model`, with an error naming the file on a shape or name mismatch.
void load_model_weights(ModelFile& file, const std::string& path, torch::nn::Module& model);

// ---- archives ----

// The first line of a libtorch message, without the C++ backtrace it carries.
std::string torch_error_line(const std::exception& e);
// Opens `path`, a `what` ("checkpoint", "model file"), with errors naming it when it is missing, a
// directory (and the file inside it a user may have meant) or unreadable.
torch::serialize::InputArchive open_archive(const std::string& path, const std::string& what);
// The archive's bytes, for a checked atomic write (common/atomic_file.h).
std::string archive_bytes(torch::serialize::OutputArchive& archive);
// A string entry of the archive; throws fist::Error naming `path` when it is missing.
std::string read_archive_string(torch::serialize::InputArchive& archive, const std::string& key, const std::string& path);

}  // namespace fist
