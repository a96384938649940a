#pragma once
// The safetensors file format, the field's standard for weight files that execute nothing when
// read: an 8-byte little-endian header length N, N bytes of JSON header
//   {"<name>": {"dtype": "F32", "shape": [..], "data_offsets": [begin, end]}, ...,
//    "__metadata__": {"<key>": "<string>", ...}}
// (padded with spaces to a multiple of 8), then the tensors' raw little-endian bytes, offsets
// counted from the first byte after the header. Reading checks every field and every offset, so a
// truncated or altered file is refused with its name and what was expected, never read past its end.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fist {

// The dtypes fist writes and reads: "F32", "F16", "I64", "I32", "U8".
int64_t safetensors_dtype_size(const std::string& dtype);  // 0 for an unknown dtype

struct SafetensorsTensor {
  std::string dtype;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;  // little-endian, row-major
  int64_t elements() const;
};

class SafetensorsWriter {
 public:
  // Adds a tensor; `bytes` must hold product(shape) elements of `dtype`. Names are unique.
  void add(const std::string& name, const std::string& dtype, std::vector<int64_t> shape, const void* data,
           size_t bytes);
  void add_f32(const std::string& name, std::vector<int64_t> shape, const std::vector<float>& values);
  void add_i64(const std::string& name, std::vector<int64_t> shape, const std::vector<int64_t>& values);
  void set_metadata(const std::string& key, const std::string& value) { metadata_[key] = value; }
  // The whole file's bytes, tensors in name order.
  std::string bytes() const;
  // Writes the file atomically (write, then rename).
  void write(const std::string& path) const;

 private:
  std::map<std::string, SafetensorsTensor> tensors_;
  std::map<std::string, std::string> metadata_;
};

class SafetensorsFile {
 public:
  // Reads and checks the whole file; throws fist::Error naming `path` and what is wrong.
  static SafetensorsFile read(const std::string& path);
  // The same for bytes in memory; `source` names them in errors.
  static SafetensorsFile parse(const std::string& bytes, const std::string& source);

  const std::string& source() const { return source_; }
  bool has(const std::string& name) const { return tensors_.count(name) > 0; }
  // The tensor, checked to have `dtype` and, when `rank` >= 0, that many dimensions; throws
  // fist::Error naming the file and the tensor otherwise (or when it is missing).
  const SafetensorsTensor& tensor(const std::string& name, const std::string& dtype, int rank = -1) const;
  std::vector<float> f32(const std::string& name, const std::vector<int64_t>& shape) const;
  std::vector<int64_t> i64(const std::string& name, const std::vector<int64_t>& shape) const;
  const std::map<std::string, SafetensorsTensor>& tensors() const { return tensors_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  // The metadata value; throws fist::Error naming the file and the key when it is missing.
  const std::string& metadata(const std::string& key) const;

 private:
  std::string source_;
  std::map<std::string, SafetensorsTensor> tensors_;
  std::map<std::string, std::string> metadata_;
};

// "[2, 3]"
std::string tensor_shape_text(const std::vector<int64_t>& shape);

}  // namespace fist
