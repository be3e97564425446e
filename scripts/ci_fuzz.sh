#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan+UBSan) in build-fuzz (shared with
# scripts/ci_sanitizers.sh, same configuration, so after it only the targets link) and runs
# each one for a bounded time from its seed corpus. Fails on a crash, sanitizer report, leak,
# timeout or out-of-memory (libFuzzer leaves the input in build-fuzz/artifacts/<target>/).
#   scripts/ci_fuzz.sh [SECONDS_PER_TARGET]     default 45 (MIMU_FUZZ_SECONDS overrides too)
# Locally, for a run of a given length:  build-fuzz/fuzz/fuzz_imu_csv -runs=1000000 \
#   -max_len=4096 build-fuzz/fuzz/seeds/imu_csv
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-${MIMU_FUZZ_SECONDS:-45}}"
targets=(imu_csv mocap_csv trajectory_csv broad_mat calibration_json alignment_json params_json)
# Largest input tried (bytes): the seeds are cut to a few KB and the readers' logic is per line.
max_len=4096

command -v clang++ >/dev/null || { echo "ci_fuzz: clang++ not found (scripts/install_deps.sh)"; exit 1; }
export CCACHE_BASEDIR="$PWD"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMIMU_BUILD_FUZZERS=ON -DMIMU_BUILD_TESTS=ON -DMIMU_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j2 --target fuzz_seeds "${targets[@]/#/fuzz_}"

# The readers take a path: each input goes through a file, in memory where possible (4x faster).
if [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
for t in "${targets[@]}"; do
  work="build-fuzz/corpus/$t"      # corpus grown by this run (the seeds stay as generated)
  artifacts="build-fuzz/artifacts/$t/"
  rm -rf "$work" "$artifacts" && mkdir -p "$work" "$artifacts"
  log="build-fuzz/fuzz_$t.log"
  echo "ci_fuzz: fuzz_$t for ${seconds} s"
  if build-fuzz/fuzz/fuzz_"$t" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 \
       -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts" \
       "$work" "build-fuzz/fuzz/seeds/$t" >"$log" 2>&1; then
    echo "ci_fuzz: fuzz_$t ok: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') executions"
  else
    echo "ci_fuzz: fuzz_$t FAILED; last lines of $log:"
    tail -n 40 "$log"
    ls "$artifacts"
    status=1
  fi
done
exit "$status"
