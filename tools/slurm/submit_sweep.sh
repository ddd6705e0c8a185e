#!/usr/bin/env bash
# Runs one pvsim sweep on a Slurm cluster as SHARDS array tasks of tools/slurm/pvsim_sweep.sbatch, waits
# for them, resubmits once every shard that failed (its task FAILED, TIMEOUT or NODE_FAIL; a rerun
# resumes it), then merges the shards into OUT/merged with `pvsim merge`.
#   SPEC=... TRIALS=... SEED=... OUT=... [PVSIM=...] [SWEEP_ARGS=...] \
#     tools/slurm/submit_sweep.sh SHARDS [SBATCH_ARGS...]
# SBATCH_ARGS go to every sbatch (e.g. --cpus-per-task=1 --partition=...). Task logs are written to
# OUT/logs/. Exits 0 when every shard finished and the merge is complete; 1, naming the shards by
# index, when a shard still failed after its resubmission or was cancelled (run the same command again:
# finished trials are kept and the shards resume); 2 on bad arguments.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
shards=${1:-}
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "usage: submit_sweep.sh SHARDS [SBATCH_ARGS...]" >&2; exit 2; }
shift
: "${SPEC:?set SPEC to the sweep spec}" "${TRIALS:?set TRIALS}" "${SEED:?set SEED}" "${OUT:?set OUT}"
# The tasks run in OUT (their logs go to OUT/logs): every path they get is absolute.
mkdir -p "$OUT/logs"
export SPEC=$(realpath "$SPEC") OUT=$(realpath "$OUT") PVSIM=${PVSIM:-$(command -v pvsim || echo pvsim)}
[[ $PVSIM == */* ]] && PVSIM=$(realpath "$PVSIM")
export TRIALS SEED SHARDS=$shards SHARD_BASE=0

# Submits array tasks $1 (e.g. 0-4 or 1,3), waits for them, and prints the indices of those that did
# not complete, each as "INDEX STATE".
run_tasks() {
  local job
  job=$(sbatch --parsable --chdir="$OUT" --array="$1" "${sbatch_args[@]}" "$here/pvsim_sweep.sbatch" | cut -d';' -f1)
  echo "submit_sweep: job $job, array tasks $1" >&2
  # --wait would end with sbatch; polling lets a cancelled job end this script too.
  while [[ -n $(squeue -h -j "$job" -o %i 2>/dev/null) ]]; do sleep 1; done
  scontrol show job -o "$job" | sed -nE 's/.*ArrayTaskId=([0-9]+) .*JobState=([A-Z_]+) .*/\1 \2/p' |
    awk '$2 != "COMPLETED"'
}
array="0-$((shards - 1))"
sbatch_args=("$@")
not_done=$(run_tasks "$array")
retry=$(awk '$2 == "FAILED" || $2 == "TIMEOUT" || $2 == "NODE_FAIL" {print $1}' <<<"$not_done" | paste -sd,)
if [[ -n $retry ]]; then
  echo "submit_sweep: shards $retry failed ($(tr '\n' ' ' <<<"$not_done")); resubmitting them" >&2
  not_done=$(run_tasks "$retry")
fi
if [[ -n $not_done ]]; then
  echo "submit_sweep: shards not finished (index, state): $(tr '\n' ';' <<<"$not_done")" \
    "logs in $OUT/logs; the same command resumes them" >&2
  exit 1
fi
"$PVSIM" merge "$OUT"/shards/* --out "$OUT/merged"
