#!/usr/bin/env bash
# A Slurm job array over a mimu batch job list: array task K runs job K (`mimu batch --only K`),
# writing OUT_DIR/<stem>/ exactly as a local `mimu batch` would (resumable: a resubmitted array
# skips the logs already complete). Needs a file system shared by the nodes.
#   N=$(MIMU batch --jobs JOBS --print-jobs | wc -l)
#   sbatch --array=1-$N scripts/slurm_batch.sbatch MIMU JOBS OUT_DIR smooth [smooth options]
# MIMU: the mimu binary (absolute path); JOBS: the job list (data/README.md).
#SBATCH --job-name=mimu-batch
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
if [ $# -lt 4 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=1-N $0 MIMU JOBS OUT_DIR COMMAND [ARGS...]" >&2
  exit 2
fi
mimu=$1 jobs=$2 out=$3
shift 3
exec "$mimu" batch --jobs "$jobs" --out-dir "$out" --only "$SLURM_ARRAY_TASK_ID" "$@"
