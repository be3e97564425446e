#!/usr/bin/env bash
# The -j 2 against -j 1 speed-up of `mimu batch ... smooth` over the BROAD trials: RUNS
# alternating runs of each into fresh output directories, the median wall time of each, their
# ratio, and whether the -j 1 and -j 2 outputs are identical (mimu batch --compare, and cmp).
#   scripts/batch_speedup.sh [BUILD_DIR (build)] [LOG_DIR ($MIMU_BROAD_DIR or ../shared/broad)] [RUNS (3)]
# Needs a quiet machine with at least 2 cores: with the kernel's autogroup scheduling (Debian's
# default) a busy machine gives this session one share of the CPU however many jobs it runs.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
logs=${2:-${MIMU_BROAD_DIR:-../shared/broad}}
runs=${3:-3}
mimu="$build/apps/mimu"
work=$(mktemp -d "${TMPDIR:-/tmp}/mimu_batch_speedup.XXXXXX")
trap 'rm -rf "$work"' EXIT
[ -x "$mimu" ] || { echo "batch_speedup: $mimu not built" >&2; exit 1; }
n=$("$mimu" batch --input-dir "$logs" --print-jobs | wc -l)
echo "mimu batch smooth over $n logs in $logs, $runs run(s) each of -j 1 and -j 2, $(nproc) cores"
declare -A times
for r in $(seq 1 "$runs"); do
  for j in 1 2; do
    rm -rf "$work/j$j"
    TIMEFORMAT='%R %U %S'  # wall, user and sys time of the batch and its children, s
    { time "$mimu" batch --input-dir "$logs" --out-dir "$work/j$j" -j "$j" smooth \
        >"$work/j$j.log" 2>&1 || { cat "$work/j$j.log"; exit 1; }; } 2>"$work/time"
    read -r t user sys <"$work/time"
    cpu=$(awk "BEGIN{printf \"%.2f\", $user + $sys}")
    times[$j]="${times[$j]:-} $t"
    echo "run $r: -j $j  $t s wall, $cpu s CPU  (load average $(cut -d' ' -f1-3 /proc/loadavg))"
  done
done
median() { tr ' ' '\n' | grep . | sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
m1=$(median <<<"${times[1]}")
m2=$(median <<<"${times[2]}")
echo "median wall time: -j 1 $m1 s, -j 2 $m2 s; speed-up $(awk "BEGIN{printf \"%.2f\", $m1 / $m2}")x"
"$mimu" batch --out-dir "$work/j1" --compare "$work/j2"
same=0
while IFS= read -r f; do
  rel=${f#"$work/j1/"}
  case "$rel" in */job.log | */summary.json) continue ;; esac
  cmp "$f" "$work/j2/$rel" && same=$((same + 1))
done < <(find "$work/j1" -type f | sort)
echo "cmp: $same files byte-identical (all but job.log and summary.json, which --compare checks)"
