#include "fist/runtime/safetensors.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace {

static_assert(sizeof(float) == 4, "safetensors F32 needs 4-byte floats");

bool little_endian_host() {
  const uint16_t one = 1;
  uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

void check_host(const std::string& source) {
  if (!little_endian_host())
    throw Error(source + ": safetensors files are little-endian, and this computer is not (not supported)");
}

}  // namespace

int64_t safetensors_dtype_size(const std::string& dtype) {
  if (dtype == "F32" || dtype == "I32") return 4;
  if (dtype == "F16") return 2;
  if (dtype == "I64") return 8;
  if (dtype == "U8") return 1;
  return 0;
}

int64_t SafetensorsTensor::elements() const {
  int64_t n = 1;
  for (const int64_t d : shape) n *= d;
  return n;
}

std::string tensor_shape_text(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

void SafetensorsWriter::add(const std::string& name, const std::string& dtype, std::vector<int64_t> shape,
                            const void* data, size_t bytes) {
  const int64_t size = safetensors_dtype_size(dtype);
  if (size == 0) throw Error("safetensors: tensor '" + name + "': unknown dtype '" + dtype + "'");
  if (name.empty() || name == "__metadata__") throw Error("safetensors: a tensor may not be named '" + name + "'");
  if (tensors_.count(name)) throw Error("safetensors: tensor '" + name + "' added twice");
  SafetensorsTensor t;
  t.dtype = dtype;
  t.shape = std::move(shape);
  for (const int64_t d : t.shape)
    if (d < 0) throw Error("safetensors: tensor '" + name + "' has a negative dimension");
  if (static_cast<size_t>(t.elements() * size) != bytes)
    throw Error("safetensors: tensor '" + name + "' of shape " + tensor_shape_text(t.shape) + " and dtype " + dtype +
                " given " + std::to_string(bytes) + " bytes");
  check_host("safetensors: tensor '" + name + "'");
  const auto* p = static_cast<const uint8_t*>(data);
  t.bytes.assign(p, p + bytes);
  tensors_[name] = std::move(t);
}

void SafetensorsWriter::add_f32(const std::string& name, std::vector<int64_t> shape, const std::vector<float>& values) {
  add(name, "F32", std::move(shape), values.data(), values.size() * sizeof(float));
}

void SafetensorsWriter::add_i64(const std::string& name, std::vector<int64_t> shape,
                                const std::vector<int64_t>& values) {
  add(name, "I64", std::move(shape), values.data(), values.size() * sizeof(int64_t));
}

std::string SafetensorsWriter::bytes() const {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata_.empty()) {
    nlohmann::ordered_json meta = nlohmann::ordered_json::object();
    for (const auto& [key, value] : metadata_) meta[key] = value;
    header["__metadata__"] = meta;
  }
  uint64_t offset = 0;
  for (const auto& [name, t] : tensors_) {
    header[name] = {{"dtype", t.dtype}, {"shape", t.shape}, {"data_offsets", {offset, offset + t.bytes.size()}}};
    offset += t.bytes.size();
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // the data starts 8-byte aligned
  const uint64_t n = text.size();
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[static_cast<size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  out += text;
  for (const auto& [name, t] : tensors_) out.append(reinterpret_cast<const char*>(t.bytes.data()), t.bytes.size());
  return out;
}

void SafetensorsWriter::write(const std::string& path) const { write_bytes_atomically(path, bytes()); }

SafetensorsFile SafetensorsFile::read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the file (expected a safetensors file)");
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw Error(path + ": reading the file failed");
  return parse(content.str(), path);
}

SafetensorsFile SafetensorsFile::parse(const std::string& bytes, const std::string& source) {
  check_host(source);
  if (bytes.size() < 8)
    throw Error(source + ": " + std::to_string(bytes.size()) +
                " bytes, too short for a safetensors file (expected an 8-byte header length first)");
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<uint8_t>(bytes[static_cast<size_t>(i)])) << (8 * i);
  if (n > bytes.size() - 8)
    throw Error(source + ": the header claims " + std::to_string(n) + " bytes but the file holds " +
                std::to_string(bytes.size() - 8) + " after its length (a truncated file, or not a safetensors file)");
  if (n < 2 || bytes[8] != '{')
    throw Error(source + ": the header is not a JSON object (not a safetensors file?)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": the header is not valid JSON (" + e.what() + ")");
  }
  if (!header.is_object()) throw Error(source + ": the header is not a JSON object");
  SafetensorsFile file;
  file.source_ = source;
  const uint64_t data_size = bytes.size() - 8 - n;
  const char* data = bytes.data() + 8 + n;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      if (!entry.is_object()) throw Error(source + ": __metadata__ is not an object of strings");
      for (const auto& [key, value] : entry.items()) {
        if (!value.is_string()) throw Error(source + ": __metadata__ '" + key + "' is not a string");
        file.metadata_[key] = value.get<std::string>();
      }
      continue;
    }
    const std::string what = source + ": tensor '" + name + "'";
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") || !entry.contains("data_offsets"))
      throw Error(what + ": expected an object with dtype, shape and data_offsets");
    const auto& dtype = entry["dtype"];
    const auto& shape = entry["shape"];
    const auto& offsets = entry["data_offsets"];
    if (!dtype.is_string() || safetensors_dtype_size(dtype.get<std::string>()) == 0)
      throw Error(what + ": dtype " + dtype.dump() + " (expected one of F32, F16, I64, I32, U8)");
    if (!shape.is_array()) throw Error(what + ": shape is not an array");
    if (!offsets.is_array() || offsets.size() != 2 || !offsets[0].is_number_unsigned() ||
        !offsets[1].is_number_unsigned())
      throw Error(what + ": data_offsets is not a pair of byte offsets");
    SafetensorsTensor t;
    t.dtype = dtype.get<std::string>();
    uint64_t elements = 1;
    for (const auto& d : shape) {
      if (!d.is_number_unsigned()) throw Error(what + ": shape " + shape.dump() + " holds a value that is not a size");
      const uint64_t v = d.get<uint64_t>();
      if (v > 0 && elements > std::numeric_limits<uint64_t>::max() / 8 / v)
        throw Error(what + ": shape " + shape.dump() + " is too large");
      elements *= v;
      t.shape.push_back(static_cast<int64_t>(v));
    }
    const uint64_t begin = offsets[0].get<uint64_t>(), end = offsets[1].get<uint64_t>();
    if (begin > end || end > data_size)
      throw Error(what + ": data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) + "] outside the " +
                  std::to_string(data_size) + " bytes of data (a truncated file?)");
    const uint64_t expected = elements * static_cast<uint64_t>(safetensors_dtype_size(t.dtype));
    if (end - begin != expected)
      throw Error(what + ": " + std::to_string(end - begin) + " bytes of data, but shape " + tensor_shape_text(t.shape) +
                  " of " + t.dtype + " needs " + std::to_string(expected));
    t.bytes.assign(data + begin, data + end);
    ranges.emplace_back(begin, end);
    file.tensors_[name] = std::move(t);
  }
  // The format's rule: the tensors tile the data without overlap or gap.
  std::sort(ranges.begin(), ranges.end());
  uint64_t at = 0;
  for (const auto& [begin, end] : ranges) {
    if (begin != at)
      throw Error(source + ": the tensors' data " + (begin < at ? "overlaps" : "leaves a gap") + " at byte " +
                  std::to_string(std::min(begin, at)) + " (not a well-formed safetensors file)");
    at = end;
  }
  if (at != data_size)
    throw Error(source + ": " + std::to_string(data_size - at) + " bytes after the last tensor's data");
  return file;
}

const SafetensorsTensor& SafetensorsFile::tensor(const std::string& name, const std::string& dtype, int rank) const {
  const auto it = tensors_.find(name);
  if (it == tensors_.end()) throw Error(source_ + ": no tensor '" + name + "' (expected in this file)");
  if (it->second.dtype != dtype)
    throw Error(source_ + ": tensor '" + name + "' is " + it->second.dtype + ", expected " + dtype);
  if (rank >= 0 && static_cast<int>(it->second.shape.size()) != rank)
    throw Error(source_ + ": tensor '" + name + "' has shape " + tensor_shape_text(it->second.shape) + ", expected " +
                std::to_string(rank) + " dimensions");
  return it->second;
}

namespace {

template <typename T>
std::vector<T> values_of(const SafetensorsFile& file, const std::string& name, const std::string& dtype,
                         const std::vector<int64_t>& shape) {
  const SafetensorsTensor& t = file.tensor(name, dtype, static_cast<int>(shape.size()));
  for (size_t i = 0; i < shape.size(); ++i)
    if (shape[i] >= 0 && t.shape[i] != shape[i]) {
      std::vector<int64_t> expected = shape;
      throw Error(file.source() + ": tensor '" + name + "' has shape " + tensor_shape_text(t.shape) +
                  ", but the header's settings need " + tensor_shape_text(expected) + " (-1: any)");
    }
  std::vector<T> values(static_cast<size_t>(t.elements()));
  if (!values.empty()) std::memcpy(values.data(), t.bytes.data(), t.bytes.size());
  return values;
}

}  // namespace

std::vector<float> SafetensorsFile::f32(const std::string& name, const std::vector<int64_t>& shape) const {
  return values_of<float>(*this, name, "F32", shape);
}

std::vector<int64_t> SafetensorsFile::i64(const std::string& name, const std::vector<int64_t>& shape) const {
  return values_of<int64_t>(*this, name, "I64", shape);
}

const std::string& SafetensorsFile::metadata(const std::string& key) const {
  const auto it = metadata_.find(key);
  if (it == metadata_.end()) throw Error(source_ + ": no __metadata__ key '" + key + "' (expected in this file)");
  return it->second;
}

}  // namespace fist
