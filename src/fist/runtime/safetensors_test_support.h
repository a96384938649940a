#pragma once
// For tests: a safetensors file's bytes with its header changed, written back with its new length.
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace fist {

inline std::string with_safetensors_header(const std::string& bytes, const std::function<void(nlohmann::json&)>& change) {
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  nlohmann::json header = nlohmann::json::parse(bytes.substr(8, n));
  change(header);
  const std::string text = header.dump();
  const uint64_t m = text.size();
  std::string out(8, '\0');
  std::memcpy(out.data(), &m, 8);
  return out + text + bytes.substr(8 + n);
}

}  // namespace fist
