#pragma once
// The kernels a reproduction computes with, pinned to choices every x86-64 CPU with AVX2 has, so
// that two CPUs compute the same numbers (docs/training.md, the same numbers on another CPU):
// OpenBLAS's Haswell kernels, ATen's AVX2 code, one OpenBLAS thread. OpenBLAS picks its kernel when
// it is loaded, before main(), so the settings take effect only in a process started with them.
#include <string>
#include <utility>
#include <vector>

namespace fist {

// The environment variables and their pinned values.
const std::vector<std::pair<std::string, std::string>>& portable_kernel_settings();
// "OPENBLAS_CORETYPE=Haswell ATEN_CPU_CAPABILITY=avx2 OPENBLAS_NUM_THREADS=1": for messages.
std::string portable_kernel_settings_text();
// Whether this process was started with every one of them.
bool portable_kernels_in_effect();
// When `argv` holds --portable-kernels and they are not in effect: starts this program again in
// place (execv of /proc/self/exe) with them set; returns otherwise. Throws fist::Error when the
// CPU has no AVX2 (the pinned kernels would not run) or the program cannot be started again.
void restart_with_portable_kernels_if_asked(int argc, char** argv);
// The kernel settings this process's environment holds ("OPENBLAS_CORETYPE=Haswell ..."), pinned
// or set by hand; "none (the CPU's own choice)" when none is set. Recorded with the build.
std::string kernel_settings_in_environment();

}  // namespace fist
