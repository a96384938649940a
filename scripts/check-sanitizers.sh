#!/usr/bin/env bash
# Builds the tests with AddressSanitizer and UndefinedBehaviorSanitizer in a build directory of
# their own (build-sanitize/, or FIST_SANITIZE_BUILD_DIR) and runs the unit tests under them, the
# Python module's tests included (the module is loaded with the sanitizer runtime preloaded).
# Not part of CI (the build takes about 25 minutes on 2 cores, the tests several times their usual
# time); run it before a change that touches memory is called done. Exits non-zero on any report.
#
# Left out, as too long under the sanitizers (each is an end-to-end run that other tests cover in
# parts): the reproductions of every method on a tiny maze and of the Kitchen's first task, and
# the multi-process suites (data-parallel training, --jobs), which start many sanitized processes.
# Also left out: Allocator.TunesTheHeapOnGlibc, which checks glibc's malloc settings, and ASan
# replaces glibc's malloc. The Kitchen's offscreen-render test runs apart with ASan's
# alloc-dealloc-mismatch check off: Mesa's software renderer (llvmpipe, through libLLVM) frees with
# free() what LLVM allocated with operator new, in Debian's own libraries, not fist's code.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${FIST_SANITIZE_BUILD_DIR:-$root/build-sanitize}
jobs=${FIST_JOBS:-$(nproc)}
bash "$root/scripts/install-deps.sh"
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFIST_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$build_dir" -j "$jobs"

# Leaks are not errors here: libtorch and the interpreter keep allocations until exit by design.
# A report makes a test fail (halt_on_error), and the test's output names the fault.
export ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=0:detect_odr_violation=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
excluded='PointMazeMethods.EveryMethodBeatsStandingStillOnATinyMaze|KitchenTask.RunsTaskOneEndToEnd|training_processes|reproduce_jobs|Allocator.TunesTheHeapOnGlibc'
rendering='KitchenRender[.]'
# The Python module is a shared object: its interpreter needs the ASan runtime loaded first.
asan_runtime=$(g++ -print-file-name=libasan.so)
ubsan_runtime=$(g++ -print-file-name=libubsan.so)
cd "$build_dir"
status=0
ctest --output-on-failure -j "$jobs" -E "$excluded|$rendering|python_module" || status=1
echo "check-sanitizers: the offscreen-render tests, alloc-dealloc-mismatch off (Mesa's llvmpipe)" >&2
ASAN_OPTIONS=$ASAN_OPTIONS:alloc_dealloc_mismatch=0 ctest --output-on-failure -R "$rendering" || status=1
echo "check-sanitizers: the Python module's tests, with the sanitizer runtime preloaded" >&2
LD_PRELOAD="$asan_runtime:$ubsan_runtime" ctest --output-on-failure -R python_module || status=1
if [ "$status" -ne 0 ]; then
  echo "check-sanitizers: FAILED (see the reports above)" >&2
  exit 1
fi
echo "check-sanitizers: every test passed under AddressSanitizer and UndefinedBehaviorSanitizer" \
     "(left out: $excluded)" >&2
