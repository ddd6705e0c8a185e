#!/bin/bash
# Slurm array job running one pvsim sweep as shards, one array task per shard (docs/sweeps.md).
#
# tools/slurm/submit_sweep.sh submits it, waits, resubmits failed shards and merges; by hand:
#
# Each array task runs `pvsim sweep ... --shard i/n` into OUT/shards/<i>/, with i counted from the
# array's first index and n the array's task count; a dependent job then merges the shards:
#
#   export SPEC=$PWD/scenes/sweeps/convergence.yaml TRIALS=500 SEED=1 OUT=$PWD/sweeps/convergence
#   export PVSIM=$PWD/build/pvsim                 # optional; default: pvsim on PATH
#   export SWEEP_ARGS="--set motion.mode=dynamic"  # optional extra pvsim sweep arguments (word-split)
#   mkdir -p logs
#   job=$(sbatch --parsable --array=0-19 tools/slurm/pvsim_sweep.sbatch)
#   sbatch --dependency=afterany:$job --export=ALL --wrap '"$PVSIM" merge "$OUT"/shards/* --out "$OUT/merged"'
#
# The shard count is the array's size (SLURM_ARRAY_TASK_COUNT); set SHARDS to override it, e.g. when
# resubmitting a subset: `sbatch --array=3,7 ...` with SHARDS=20 reruns shards 3 and 7 of 20 (index =
# SLURM_ARRAY_TASK_ID - SHARD_BASE, SHARD_BASE defaults to the array's first index, so set
# SHARD_BASE=0 for such subsets). A rerun resumes: finished trials are skipped.
#
# --signal sends SIGTERM to pvsim 120 s before the time limit; pvsim then stops after its running
# episodes, records what finished and exits 1, and the same task resubmitted picks up from there.
# The merge is run afterany, so it also merges shards that stopped early; `pvsim merge` exits 1 and
# says so when trials are missing, and `pvsim sweep ... --out OUT/merged` (no --shard) fills them in.
#
#SBATCH --job-name=pvsim-sweep
#SBATCH --cpus-per-task=2
#SBATCH --mem-per-cpu=1G
#SBATCH --time=04:00:00
#SBATCH --signal=TERM@120
#SBATCH --output=logs/pvsim-sweep-%A_%a.out
set -euo pipefail

: "${SPEC:?set SPEC to the sweep spec}"
: "${TRIALS:?set TRIALS to the trials of the whole sweep}"
: "${SEED:?set SEED to the seed of the draws}"
: "${OUT:?set OUT to the output folder}"
: "${SLURM_ARRAY_TASK_ID:?submit as an array job: sbatch --array=0-N}"
PVSIM="${PVSIM:-pvsim}"
shards="${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set SHARDS}}"
base="${SHARD_BASE:-${SLURM_ARRAY_TASK_MIN:-0}}"
index=$((SLURM_ARRAY_TASK_ID - base))
if ((index < 0 || index >= shards)); then
  echo "pvsim_sweep.sbatch: task $SLURM_ARRAY_TASK_ID gives shard $index, outside 0..$((shards - 1))" >&2
  exit 2
fi
jobs="${SLURM_CPUS_PER_TASK:-1}"
# pvsim sets LP_NUM_THREADS=1 itself when --jobs > 1 (one llvmpipe thread per worker); with one worker,
# llvmpipe's threads may use the task's other cores.

mkdir -p "$OUT/shards"
read -r -a extra <<< "${SWEEP_ARGS:-}"
# srun makes pvsim a job step, so --signal reaches it; exec hands it the task's exit status.
exec srun --ntasks=1 --cpus-per-task="$jobs" "$PVSIM" sweep "$SPEC" --trials "$TRIALS" --seed "$SEED" \
  --jobs "$jobs" --shard "$index/$shards" --out "$OUT/shards/$index" "${extra[@]}"
