#!/usr/bin/env bash
# Builds the fuzz targets with clang + libFuzzer (ASan + UBSan) and fuzzes each for a bounded
# time, one at a time, starting from the checked-in corpus (new inputs go to a scratch corpus,
# crashes to fuzz/findings/).
#   fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]     default 60 s, every target
#   FUZZ_RUNS=N      stop each target after N executions instead (e.g. 1000000)
#   FUZZ_BUILD_DIR   build directory (default build-fuzz)
# A crash leaves crash-*/leak-*/timeout-*/oom-* in fuzz/findings/NAME/; replay one with
#   build-fuzz/fuzz/fuzz_NAME fuzz/findings/NAME/crash-...
set -euo pipefail
cd "$(dirname "$0")/.."
SRC_DIR=$(pwd -P)
BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}
SECONDS_PER_TARGET=${1:-60}
shift || true
TARGETS=("$@")
((${#TARGETS[@]})) || TARGETS=(csv_reader dataset calibration_json pass_config tle model_file flight_log)

CC=${CC:-clang-14}
CXX=${CXX:-clang++-14}
launcher=()
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR="$SRC_DIR"
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
generator=()
[[ -f "$BUILD_DIR/CMakeCache.txt" ]] || ! command -v ninja >/dev/null 2>&1 || generator=(-G Ninja)
cmake -S . -B "$BUILD_DIR" "${generator[@]}" "${launcher[@]}" \
  -DCMAKE_C_COMPILER="$CC" -DCMAKE_CXX_COMPILER="$CXX" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DMAGCAL_SANITIZE=address,undefined,fuzzer-no-link -DMAGCAL_FUZZ_ENGINE=ON \
  -DMAGCAL_BUILD_FUZZ=ON -DMAGCAL_BUILD_TESTS=OFF -DMAGCAL_BUILD_APPS=OFF -DMAGCAL_BUILD_BENCH=OFF
cmake --build "$BUILD_DIR" -j"$(nproc)" --target $(printf 'fuzz_%s ' "${TARGETS[@]}")

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for t in "${TARGETS[@]}"; do
  work="$BUILD_DIR/fuzz/corpus_$t"
  findings="fuzz/findings/$t"
  mkdir -p "$work" "$findings"
  limit=(-max_total_time="$SECONDS_PER_TARGET")
  [[ -n "${FUZZ_RUNS:-}" ]] && limit=(-runs="$FUZZ_RUNS")
  echo "=== fuzz_$t ${limit[*]}"
  # -rss_limit_mb: a reader that grows without bound is a finding; -timeout: so is a hang.
  if ! "$BUILD_DIR/fuzz/fuzz_$t" "$work" "fuzz/corpus/$t" "${limit[@]}" \
      -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 -max_len=65536 \
      -artifact_prefix="$findings/" -print_final_stats=1 >"$BUILD_DIR/fuzz/log_$t.txt" 2>&1; then
    status=1
    grep -A40 -m1 '^==[0-9]*==ERROR' "$BUILD_DIR/fuzz/log_$t.txt" || true
  fi
  tail -n 8 "$BUILD_DIR/fuzz/log_$t.txt"  # the final stats; the whole log stays beside it
done
exit $status
