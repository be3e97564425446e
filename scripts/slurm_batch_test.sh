#!/usr/bin/env bash
# Runs `mimu batch` as a Slurm job array on a single-node Slurm started on this machine, and
# checks its outputs equal a local `mimu batch -j 2` run's, file for file. Not part of ctest:
# it needs root (packages, daemons) and a few minutes.
#   sudo scripts/slurm_batch_test.sh [BUILD_DIR (build)] [LOG_DIR (../shared/broad)] [WORK_DIR]
# Installs slurm-wlm, munge and jq when missing, writes a minimal slurm.conf into WORK_DIR
# (the system's /etc/slurm is not touched: SLURM_CONF points at ours), starts munged (unless
# one runs), slurmctld and slurmd, submits scripts/slurm_batch.sbatch with --array over the job
# list built from LOG_DIR, waits, compares, prints the sbatch / sacct / log lines and stops the
# daemons it started. Exit 0 only when every output matches.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=$(realpath "${1:-build}")
logs=$(realpath "${2:-../shared/broad}")
work=$(realpath -m "${3:-$build/slurm_test}")
mimu="$build/apps/mimu"
[ -x "$mimu" ] || { echo "slurm_batch_test: $mimu not built" >&2; exit 1; }
[ -d "$logs" ] || { echo "slurm_batch_test: $logs: no such directory" >&2; exit 1; }
if [ "$(id -u)" -ne 0 ]; then echo "slurm_batch_test: run as root (sudo)" >&2; exit 1; fi

need=()
for p in slurm-wlm munge jq; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "== installing ${need[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${need[@]}"
fi

rm -rf "$work"
mkdir -p "$work"/{state,spool,slurm_out}
export SLURM_CONF="$work/slurm.conf"
node_line=$(slurmd -C | head -1)  # NodeName=<host> CPUs=... as slurmd sees the hardware
node=$(sed 's/^NodeName=\([^ ]*\).*/\1/' <<<"$node_line")
cat >"$SLURM_CONF" <<EOF
# Single-node test cluster of scripts/slurm_batch_test.sh (root daemons, no cgroups, no
# accounting database: the job completion log stands in for sacct's records).
ClusterName=mimutest
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$work/jobcomp.log
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
sed -i 's/ UpTime=[^ ]*//' "$SLURM_CONF"

started=()
stop_daemons() {
  for pidfile in "${started[@]}"; do
    [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
  done
}
trap stop_daemons EXIT

echo "== starting munged, slurmctld, slurmd"
if ! munge -n </dev/null >/dev/null 2>&1; then
  mkdir -p /run/munge && chown munge:munge /run/munge && chmod 0755 /run/munge
  runuser -u munge -- /usr/sbin/munged
  started+=(/run/munge/munged.pid)
fi
munge -n </dev/null | unmunge | grep STATUS
slurmctld -f "$SLURM_CONF"
started+=("$work/slurmctld.pid")
slurmd -f "$SLURM_CONF"
started+=("$work/slurmd.pid")
for _ in $(seq 1 30); do
  sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed)' && break
  sleep 1
done
sinfo

echo "== job list"
"$mimu" batch --input-dir "$logs" --print-jobs >"$work/jobs.txt"
n=$(wc -l <"$work/jobs.txt")
cat "$work/jobs.txt"

echo "== sbatch --array=1-$n (waits for the array)"
cd "$work/slurm_out"
t0=$(date +%s.%N)
jobid=$(sbatch --parsable --wait --array="1-$n" "$root/scripts/slurm_batch.sbatch" \
  "$mimu" "$work/jobs.txt" "$work/slurm" smooth) || true
t1=$(date +%s.%N)
cd "$root"
echo "sbatch: job $jobid, array 1-$n, $(awk "BEGIN{printf \"%.1f\", $t1 - $t0}") s"
echo "== sacct"
sacct -j "$jobid" 2>&1 || true
echo "== job completion log ($work/jobcomp.log)"
cat "$work/jobcomp.log" || true
echo "== array task logs (last line each)"
for f in "$work"/slurm_out/slurm-*.out; do echo "$(basename "$f"): $(tail -n 1 "$f")"; done

echo "== local batch -j 2 over the same job list"
"$mimu" batch --jobs "$work/jobs.txt" --out-dir "$work/local" -j 2 smooth

echo "== comparison (cmp; summary.json by jq without its wall-time keys; job.log left out)"
fail=0
count=0
while IFS= read -r f; do
  rel=${f#"$work/local/"}
  case "$rel" in
    */job.log) continue ;;
    */summary.json)
      drop='del(.solve_time_s, .total_time_s, .stage_times)'
      if ! cmp -s <(jq -S "$drop" "$f") <(jq -S "$drop" "$work/slurm/$rel"); then
        echo "differs: $rel"; fail=1
      fi ;;
    *) cmp "$f" "$work/slurm/$rel" || fail=1 ;;
  esac
  count=$((count + 1))
done < <(find "$work/local" -type f | sort)
if ! diff <(cd "$work/local" && find . -type f | sort) <(cd "$work/slurm" && find . -type f | sort); then
  echo "the two runs hold different file lists"; fail=1
fi
"$mimu" batch --out-dir "$work/local" --compare "$work/slurm" || fail=1
if [ $fail -ne 0 ]; then
  echo "slurm_batch_test: FAILED: the Slurm array's outputs differ from the local batch's"
  exit 1
fi
echo "slurm_batch_test: OK: $count files of $n logs identical (Slurm array vs local -j 2)"
