#include "fist/models/model_file.h"

#include <filesystem>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace fs = std::filesystem;

// The first line of a libtorch message, without the C++ backtrace it carries.
std::string torch_error_line(const std::exception& e) {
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
    throw Error(path + ": cannot read " + what + " (not a file written by fist?): " + torch_error_line(e));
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

std::string read_archive_string(torch::serialize::InputArchive& archive, const std::string& key, const std::string& path) {
  c10::IValue value;
  if (!archive.try_read(key, value) || !value.isString())
    throw Error(path + ": missing entry '" + key + "' (not a file written by fist?)");
  return value.toStringRef();
}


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
  file.kind = read_archive_string(archive, "kind", path);
  if (file.kind != expected_kind)
    throw Error(path + ": holds a " + file.kind + ", expected a " + expected_kind);
  file.config_json = read_archive_string(archive, "config", path);
  file.info_json = read_archive_string(archive, "info", path);
  try {
    archive.read("model", file.weights);
  } catch (const std::exception& e) {
    throw Error(path + ": no weights in model file: " + torch_error_line(e));
  }
  return file;
}

void load_model_weights(ModelFile& file, const std::string& path, torch::nn::Module& model) {
  try {
    model.load(file.weights);
  } catch (const std::exception& e) {
    throw Error(path + ": weights do not match the model config stored with them: " + torch_error_line(e));
  }
}
}  // namespace fist
