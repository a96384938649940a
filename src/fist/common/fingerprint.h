#pragma once
// FNV-1a, 64 bits: what names a file's bytes (a user's demo file, the model a fine-tuning starts
// from) and a stage's settings (the stage cache's directory names), in one place.
#include <cstddef>
#include <cstdint>
#include <string>

namespace fist {

constexpr uint64_t kFnv1aOffsetBasis = 0xcbf29ce484222325ull;

// The hash of `size` bytes at `data`, continuing from `hash` (the offset basis for a fresh one).
uint64_t fnv1a(const void* data, size_t size, uint64_t hash = kFnv1aOffsetBasis);
// 16 lower-case hex digits.
std::string hex64(uint64_t value);
// The hash (hex) of a file's bytes; throws fist::Error naming the file when unreadable.
std::string file_fingerprint(const std::string& path);

}  // namespace fist
