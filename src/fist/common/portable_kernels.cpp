#include "fist/common/portable_kernels.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "fist/common/error.h"

namespace fist {

const std::vector<std::pair<std::string, std::string>>& portable_kernel_settings() {
  static const std::vector<std::pair<std::string, std::string>> settings = {
      {"OPENBLAS_CORETYPE", "Haswell"},  // OpenBLAS's AVX2 kernels, whatever the CPU would pick
      {"ATEN_CPU_CAPABILITY", "avx2"},   // ATen's vectorised code for AVX2, not AVX-512's
      {"OPENBLAS_NUM_THREADS", "1"},     // a sum in one order
  };
  return settings;
}

std::string portable_kernel_settings_text() {
  std::string text;
  for (const auto& [name, value] : portable_kernel_settings()) text += (text.empty() ? "" : " ") + name + "=" + value;
  return text;
}

bool portable_kernels_in_effect() {
  for (const auto& [name, value] : portable_kernel_settings()) {
    const char* set = std::getenv(name.c_str());
    if (!set || value != set) return false;
  }
  return true;
}

void restart_with_portable_kernels_if_asked(int argc, char** argv) {
  bool asked = false;
  for (int i = 1; i < argc; ++i) asked = asked || std::strcmp(argv[i], "--portable-kernels") == 0;
  if (!asked || portable_kernels_in_effect()) return;
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2"))
    throw Error("--portable-kernels pins AVX2 kernels, but this CPU has no AVX2: run without it");
  for (const auto& [name, value] : portable_kernel_settings()) setenv(name.c_str(), value.c_str(), 1);
  execv("/proc/self/exe", argv);
  throw Error(std::string("--portable-kernels: cannot start fist again with the pinned kernels (") +
              std::strerror(errno) + "); set " + portable_kernel_settings_text() + " in the environment and run it again");
}

std::string kernel_settings_in_environment() {
  std::string text;
  for (const auto& [name, value] : portable_kernel_settings())
    if (const char* set = std::getenv(name.c_str())) text += (text.empty() ? "" : " ") + name + "=" + set;
  return text.empty() ? "none (the CPU's own choice)" : text;
}

}  // namespace fist
