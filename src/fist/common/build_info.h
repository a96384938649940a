#pragma once
// What built this fist and what it computes with: recorded in every result.json, every stage's
// config.json and every results page, so that results of different code are never mixed unseen.
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace fist {

struct BuildInfo {
  // The release version, and in a git checkout `git describe --always --dirty` of the source at
  // build time after a '+' ("0.1.0+1cd50ae4f2b1-dirty"); what `fist report` compares.
  std::string version;
  std::string build_type;  // CMake's (Release, Debug, ...)
  // The BLAS library the process loaded (its real path) and, for OpenBLAS, its configuration and
  // the kernel it chose for this CPU ("OpenBLAS 0.3.21 DYNAMIC_ARCH ... Haswell"); "none loaded".
  std::string blas;
  // The CPU it runs on (/proc/cpuinfo's model name, with "AVX-512" when it has it): another CPU's
  // kernels may round otherwise, so its numbers may differ in their last bits. "unknown" elsewhere.
  std::string cpu;
  // The kernel settings of its environment (portable_kernels.h: kernel_settings_in_environment).
  std::string kernels;
};
const BuildInfo& build_info();
// {"version": ..., "build_type": ..., "blas": ..., "cpu": ..., "kernels": ...}
nlohmann::json build_info_json();

// Defined in the file cmake/source_version.cmake generates at build time.
const char* source_version();

}  // namespace fist
