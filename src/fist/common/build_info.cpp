#include "fist/common/build_info.h"

#include <dlfcn.h>
#include <link.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "fist/common/portable_kernels.h"

namespace fist {
namespace {

// The first loaded shared object whose file name says BLAS (libblas, libopenblas, MKL).
int find_blas(dl_phdr_info* info, size_t, void* out) {
  const std::string path = info->dlpi_name ? info->dlpi_name : "";
  const std::string name = std::filesystem::path(path).filename().string();
  if (name.find("blas") == std::string::npos && name.find("mkl_rt") == std::string::npos) return 0;
  std::error_code ec;
  const auto real = std::filesystem::canonical(path, ec);
  *static_cast<std::string*>(out) = ec ? path : real.string();
  return 1;
}

std::string blas_in_use() {
  std::string library;
  dl_iterate_phdr(find_blas, &library);
  // OpenBLAS says which kernel it picked at load (OPENBLAS_CORETYPE overrides it).
  using Text = char* (*)();
  const auto config = reinterpret_cast<Text>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  const auto core = reinterpret_cast<Text>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  std::string text = library.empty() ? std::string("none loaded") : library;
  if (config && core) text += " (" + std::string(config()) + ", kernel " + core() + ")";
  return text;
}

std::string cpu_in_use() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model, flags;
  while (std::getline(in, line) && (model.empty() || flags.empty())) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, line.find_last_not_of(" \t", colon - 1) + 1);
    const std::string value = colon + 2 <= line.size() ? line.substr(colon + 2) : "";
    if (key == "model name" && model.empty()) model = value;
    if (key == "flags" && flags.empty()) flags = " " + value + " ";
  }
  if (model.empty()) return "unknown";
  return model + (flags.find(" avx512f ") != std::string::npos ? " (AVX-512)" : "");
}

}  // namespace

const BuildInfo& build_info() {
  static const BuildInfo info{source_version(), FIST_BUILD_TYPE, blas_in_use(), cpu_in_use(),
                              kernel_settings_in_environment()};
  return info;
}

nlohmann::json build_info_json() {
  const BuildInfo& b = build_info();
  return {{"version", b.version}, {"build_type", b.build_type}, {"blas", b.blas}, {"cpu", b.cpu}, {"kernels", b.kernels}};
}

}  // namespace fist
