#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (gcc), in build-asan:
# -O1 for speed, frame pointers for readable stacks, and every UB finding fatal so a report
# fails its test. Benchmarks are off (they are not tests). Prints the build and test times.
#   scripts/ci_sanitizers.sh            (MIMU_JOBS=N: build jobs, default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
export CCACHE_BASEDIR="$PWD"
start=$(date +%s)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" -DMIMU_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"${MIMU_JOBS:-2}"
built=$(date +%s)
# Leaks are findings too; halt_on_error makes a UBSan report exit non-zero even where a
# sanitized process's exit code is not looked at (the CLI tests check exit codes and output).
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir build-asan --output-on-failure -j2
done_at=$(date +%s)
echo "ci_sanitizers: build $((built - start)) s, tests $((done_at - built)) s"
