#pragma once
// Heap settings for training loops. A training step allocates and frees the same multi-megabyte
// activation tensors every step; with glibc's defaults those blocks are mmap'ed and unmapped each
// time, so every step pays page faults and kernel zeroing for memory it just gave back (about a
// quarter of a PointMaze step on one core). Keeping freed memory in the heap removes that.
namespace fist {

// Makes glibc malloc serve blocks up to 32 MiB from the heap and never trim it below 1 GiB of free
// space. Process-wide; safe to call more than once. Returns false where the C library refused
// (non-glibc platforms: a no-op).
bool keep_freed_memory_for_reuse();

}  // namespace fist
