#include "fist/common/build_info.h"

#include <dlfcn.h>
#include <link.h>

#include <filesystem>

#include <nlohmann/json.hpp>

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

}  // namespace

const BuildInfo& build_info() {
  static const BuildInfo info{source_version(), FIST_BUILD_TYPE, blas_in_use()};
  return info;
}

nlohmann::json build_info_json() {
  const BuildInfo& b = build_info();
  return {{"version", b.version}, {"build_type", b.build_type}, {"blas", b.blas}};
}

}  // namespace fist
