#include "fist/runtime/safetensors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/test_support.h"
#include "fist/runtime/safetensors_test_support.h"

namespace fist {
namespace {

SafetensorsWriter two_tensors() {
  SafetensorsWriter w;
  w.add_f32("b", {2, 3}, {1.f, -2.f, 3.5f, 1e-30f, 0.f, -0.f});
  w.add_i64("a", {2}, {7, -9});
  w.set_metadata("note", "x");
  return w;
}


}  // namespace

TEST(Safetensors, RoundTripsValuesMetadataAndBytes) {
  const std::string bytes = two_tensors().bytes();
  const SafetensorsFile f = SafetensorsFile::parse(bytes, "mem");
  EXPECT_EQ(f.f32("b", {2, 3}), (std::vector<float>{1.f, -2.f, 3.5f, 1e-30f, 0.f, -0.f}));
  EXPECT_TRUE(std::signbit(f.f32("b", {2, 3})[5]));
  EXPECT_EQ(f.i64("a", {2}), (std::vector<int64_t>{7, -9}));
  EXPECT_EQ(f.metadata("note"), "x");
  // The layout the format prescribes: the length, a JSON object, data 8-byte aligned, tensors tiling the data.
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  EXPECT_EQ(n % 8, 0u);
  EXPECT_EQ(bytes[8], '{');
  EXPECT_EQ(bytes.size(), 8 + n + 2 * 8 + 6 * 4);
  const std::string path = test_path("round_trip.safetensors");
  two_tensors().write(path);
  EXPECT_EQ(read_text_file(path), bytes);
}

TEST(Safetensors, RefusesTruncatedAndMalformedFilesNamingThem) {
  const std::string bytes = two_tensors().bytes();
  expect_error([&] { SafetensorsFile::parse(bytes.substr(0, 5), "f.st"); }, {"f.st", "too short"});
  expect_error([&] { SafetensorsFile::parse(bytes.substr(0, 40), "f.st"); }, {"f.st", "truncated"});
  expect_error([&] { SafetensorsFile::parse(bytes.substr(0, bytes.size() - 4), "f.st"); },
               {"f.st", "tensor 'b'", "outside", "truncated"});
  std::string not_json = bytes;
  not_json[8] = '[';
  expect_error([&] { SafetensorsFile::parse(not_json, "f.st"); }, {"f.st", "not a JSON object"});
  expect_error([&] { SafetensorsFile::parse(std::string("\x04\0\0\0\0\0\0\0abcd", 12), "f.st"); }, {"f.st", "not a JSON object"});
  expect_error([&] { SafetensorsFile::parse(bytes + "xx", "f.st"); }, {"f.st", "2 bytes after the last tensor"});
  const auto changed = [&](const std::function<void(nlohmann::json&)>& change) {
    return SafetensorsFile::parse(with_safetensors_header(bytes, change), "f.st");
  };
  expect_error([&] { changed([](nlohmann::json& h) { h["b"]["shape"] = {3, 3}; }); },
               {"f.st", "tensor 'b'", "24 bytes of data", "[3, 3]", "needs 36"});
  expect_error([&] { changed([](nlohmann::json& h) { h["b"]["dtype"] = "BF16"; }); }, {"f.st", "tensor 'b'", "dtype"});
  expect_error([&] { changed([](nlohmann::json& h) { h["b"]["data_offsets"] = {8, 32}; }); }, {"f.st", "overlaps"});
  expect_error([&] { changed([](nlohmann::json& h) { h["__metadata__"]["note"] = 3; }); },
               {"f.st", "__metadata__ 'note'", "not a string"});
  const SafetensorsFile f = SafetensorsFile::parse(bytes, "f.st");
  expect_error([&] { f.f32("a", {2}); }, {"f.st", "tensor 'a' is I64, expected F32"});
  expect_error([&] { f.f32("b", {3, 2}); }, {"f.st", "tensor 'b' has shape [2, 3]"});
  expect_error([&] { f.f32("c", {1}); }, {"f.st", "no tensor 'c'"});
  expect_error([] { SafetensorsFile::read(test_path("no_such.safetensors")); }, {"no_such.safetensors", "cannot open"});
}

}  // namespace fist
