#pragma once
// Typed reading of a JSON object for the project's config files (training configs, policy specs):
// every value checked, every error naming the file and the dotted key, and unknown keys refused
// with the keys known there.
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"

namespace fist {

// Reads typed values out of one JSON object, remembering which keys were used so that the rest
// can be reported as unknown. `prefix` is the dotted path of the object ("model." for nested).
class JsonObjectReader {
 public:
  using Json = nlohmann::ordered_json;

  JsonObjectReader(const Json& object, const std::string& source, std::string prefix)
      : object_(object), source_(source), prefix_(std::move(prefix)) {
    if (!object_.is_object())
      fail(prefix_.empty() ? "the top level" : "'" + prefix_.substr(0, prefix_.size() - 1) + "'",
           "must be a JSON object, got " + type_of(object_));
  }

  template <typename Int>
  void integer(const char* key, Int& out) {
    const Json* v = find(key);
    if (!v) return;
    double value = 0;
    if (v->is_number_integer()) {
      if (v->is_number_unsigned()) {
        const auto u = v->get<uint64_t>();
        if (u > static_cast<uint64_t>(std::numeric_limits<Int>::max())) out_of_range(key, v->dump());
        out = static_cast<Int>(u);
        return;
      }
      const auto i = v->get<int64_t>();
      if (i < static_cast<int64_t>(std::numeric_limits<Int>::min()) ||
          (i > 0 && static_cast<uint64_t>(i) > static_cast<uint64_t>(std::numeric_limits<Int>::max())))
        out_of_range(key, v->dump());
      out = static_cast<Int>(i);
      return;
    }
    if (v->is_number_float()) {
      value = v->get<double>();
      if (std::floor(value) == value && std::fabs(value) < 9.0e15) {
        if (value < static_cast<double>(std::numeric_limits<Int>::min()) ||
            value > static_cast<double>(std::numeric_limits<Int>::max()))
          out_of_range(key, v->dump());
        out = static_cast<Int>(value);
        return;
      }
    }
    fail(quoted(key), "must be an integer, got " + v->dump());
  }

  void number(const char* key, double& out) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_number()) fail(quoted(key), "must be a number, got " + v->dump());
    out = v->get<double>();
  }

  void boolean(const char* key, bool& out) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_boolean()) fail(quoted(key), "must be true or false, got " + v->dump());
    out = v->get<bool>();
  }

  void string(const char* key, std::string& out) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_string()) fail(quoted(key), "must be a string, got " + v->dump());
    out = v->get<std::string>();
  }

  // Parses an enum-like string with `parse`; its error message is kept and located.
  template <typename T, typename Parse>
  void choice(const char* key, T& out, Parse parse) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_string()) fail(quoted(key), "must be a string, got " + v->dump());
    try {
      out = parse(v->get<std::string>());
    } catch (const Error& e) {
      fail(quoted(key), e.what());
    }
  }

  // A nested object, or null when absent.
  const Json* object(const char* key) { return find(key); }
  void ignore(const char* key) { find(key); }

  // Throws on the first key that no getter asked for.
  void finish() const {
    for (auto it = object_.begin(); it != object_.end(); ++it)
      if (!used_.count(it.key())) {
        std::string known;
        for (const auto& k : asked_) known += (known.empty() ? "" : ", ") + k;
        throw Error(source_ + ": unknown key '" + prefix_ + it.key() + "'" +
                    (known.empty() ? "" : " (known keys here: " + known + ")"));
      }
  }

  [[noreturn]] void fail(const std::string& what, const std::string& message) const {
    throw Error(source_ + ": " + what + " " + message);
  }
  std::string quoted(const char* key) const { return "key '" + prefix_ + key + "'"; }

 private:
  const Json* find(const char* key) {
    asked_.push_back(key);
    const auto it = object_.find(key);
    if (it == object_.end()) return nullptr;
    used_.insert(key);
    return &*it;
  }
  [[noreturn]] void out_of_range(const char* key, const std::string& value) const {
    fail(quoted(key), "is out of range: " + value);
  }
  static std::string type_of(const Json& v) { return v.type_name(); }

  const Json& object_;
  const std::string& source_;
  std::string prefix_;
  std::set<std::string> used_;
  std::vector<std::string> asked_;
};

}  // namespace fist
