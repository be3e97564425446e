#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer, in build-fuzz: the
# clang build of the fuzz targets (MIMU_BUILD_FUZZERS, every library and test compiled with
# -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer, plus
# libFuzzer's coverage hooks, which cost the tests little), so CI compiles the libraries once
# for both this suite and scripts/ci_fuzz.sh. RelWithDebInfo (-O2; line tables only, see
# CMakeLists.txt): readable stacks at a tolerable speed. Benchmarks and the Python module are
# off. Prints the build and test times.
#   scripts/ci_sanitizers.sh            (MIMU_JOBS=N: build jobs, default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang++ >/dev/null || { echo "ci_sanitizers: clang++ not found (scripts/install_deps.sh)"; exit 1; }
export CCACHE_BASEDIR="$PWD"
start=$(date +%s)
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMIMU_BUILD_FUZZERS=ON -DMIMU_BUILD_TESTS=ON -DMIMU_BUILD_BENCH=OFF \
  -DMIMU_BUILD_PYTHON=OFF >/dev/null
cmake --build build-fuzz -j"${MIMU_JOBS:-2}"
built=$(date +%s)
# Every finding fails: UBSan halts, ASan reports leaks too.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Not here, with the reason (both run in the plain suite): the Python module (a sanitized
# extension needs the ASan runtime preloaded into the interpreter) and package_consumer (the
# consumer project is compiled without the sanitizers, so it cannot link the sanitized
# libraries).
ctest --test-dir build-fuzz --output-on-failure -j2 -E '^package_consumer$'
echo "ci_sanitizers: not run under the sanitizers: the python_* tests and package_consumer" \
     "(see the comment above; the plain suite runs them)"
done_at=$(date +%s)
echo "ci_sanitizers: build $((built - start)) s, tests $((done_at - built)) s"
