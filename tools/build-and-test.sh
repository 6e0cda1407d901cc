#!/usr/bin/env bash
# Configures, builds and runs every test (the README's test command): the Release build, then the
# whole test suite again under AddressSanitizer + UndefinedBehaviorSanitizer (-O1 -g1: line
# tables are all the reports need, and compile 22 % faster than -g; benchmarks off, every finding
# fatal; the Python module is left out there: an instrumented extension cannot load into the
# uninstrumented interpreter), with the fuzz corpora replayed through their parsers
# (fuzz/corpus/README.md).
#   BUILD_DIR       Release build directory (default build)
#   SAN_BUILD_DIR   sanitizer build directory (default build-asan)
#   MAGCAL_SKIP_SANITIZE=1  only the Release build and its tests
# Ninja and ccache are used when installed; CCACHE_BASEDIR is the source tree, so a clone at any
# path shares the cache.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC_DIR=$(pwd -P)
BUILD_DIR=${BUILD_DIR:-build}
SAN_BUILD_DIR=${SAN_BUILD_DIR:-build-asan}
JOBS=$(nproc)

generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
launcher=()
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR="$SRC_DIR"
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# An existing build directory keeps its generator.
gen_for() { [[ -f "$1/CMakeCache.txt" ]] || printf '%s\n' "${generator[@]}"; }

step() { printf '\n=== %s (%ds)\n' "$1" "$SECONDS"; }

step "Release build"
mapfile -t g < <(gen_for "$BUILD_DIR")
cmake -S . -B "$BUILD_DIR" "${g[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j"$JOBS"
step "Release tests"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS"

if [[ "${MAGCAL_SKIP_SANITIZE:-0}" != 1 ]]; then
  step "ASan+UBSan build"
  mapfile -t g < <(gen_for "$SAN_BUILD_DIR")
  cmake -S . -B "$SAN_BUILD_DIR" "${g[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DMAGCAL_SANITIZE=address,undefined -DMAGCAL_BUILD_BENCH=OFF -DMAGCAL_BUILD_FUZZ=ON \
    -DMAGCAL_BUILD_PYTHON=OFF
  cmake --build "$SAN_BUILD_DIR" -j"$JOBS"
  step "ASan+UBSan tests"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=0
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS="suppressions=$SRC_DIR/tools/lsan.supp:print_suppressions=0"
  ctest --test-dir "$SAN_BUILD_DIR" --output-on-failure -j"$JOBS"
fi
step "done"
