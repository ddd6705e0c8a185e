#!/usr/bin/env bash
# The ctest test slurm.sweep (label extended-slurm): a one-node Slurm cluster (tools/slurm/local_cluster.sh)
# runs a small sweep as 3 array tasks of tools/slurm/pvsim_sweep.sbatch (tools/slurm/submit_sweep.sh),
# and the merged results must equal a local `pvsim sweep` of the same seed, timing columns aside:
#   1. shard 1 fails on its first run (a PVSIM wrapper exits 1 once): it is resubmitted, by index;
#   2. a job of 2 shards (both run at once on 2 cores) is cancelled after each shard recorded one
#      episode: submit_sweep.sh reports the shards by index and exits 1; the same command resumes them.
#   slurm_sweep_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$1
build_dir=$2
work=$build_dir/slurm_test
rm -rf "$work"
mkdir -p "$work"
cluster=$work/cluster
trap 'bash "$source_dir/tools/slurm/local_cluster.sh" stop "$cluster" >/dev/null 2>&1 || true' EXIT
bash "$source_dir/tools/slurm/local_cluster.sh" start "$cluster"
export SLURM_CONF=$cluster/slurm.conf

pvsim=$build_dir/pvsim
export SPEC=$source_dir/scenes/sweeps/convergence.yaml TRIALS=6 SEED=5
export SWEEP_ARGS="--set stop.max_iterations=6"
"$pvsim" sweep "$SPEC" --trials "$TRIALS" --seed "$SEED" $SWEEP_ARGS --quiet --out "$work/local" >/dev/null
submit=$source_dir/tools/slurm/submit_sweep.sh
compare=$source_dir/tests/slurm/same_sweep_results.py

echo "== a shard that fails once is resubmitted"
cat >"$work/fails_once.sh" <<WRAPPER
#!/bin/bash
# pvsim, except that shard 1's first run exits 1 before it starts.
if [[ " \$* " == *" --shard 1/3 "* ]] && mkdir "$work/shard1-failed" 2>/dev/null; then
  echo "fails_once: shard 1 fails this time" >&2
  exit 1
fi
exec "$pvsim" "\$@"
WRAPPER
chmod +x "$work/fails_once.sh"
OUT=$work/failed PVSIM=$work/fails_once.sh bash "$submit" 3 --cpus-per-task=1 >/dev/null 2>"$work/failed.err"
cat "$work/failed.err"
grep -q "shards 1 failed" "$work/failed.err"
python3 "$compare" "$work/local" "$work/failed/merged"

echo "== a cancelled job, rerun, resumes"
# Each shard records one episode (--limit 1), then waits to be cancelled.
cat >"$work/then_waits.sh" <<WRAPPER
#!/bin/bash
"$pvsim" "\$@" --limit 1 || true
exec sleep 600
WRAPPER
chmod +x "$work/then_waits.sh"
OUT=$work/cancelled PVSIM=$work/then_waits.sh bash "$submit" 2 --cpus-per-task=1 \
  >/dev/null 2>"$work/cancelled.err" &
submitter=$!
for _ in $(seq 240); do
  recorded=$(cat "$work"/cancelled/shards/*/trials.jsonl 2>/dev/null | wc -l || true)
  ((recorded >= 2)) && break
  sleep 0.5
done
echo "recorded before the cancel: $recorded episodes"
((recorded >= 2))
scancel --user=root
status=0
wait "$submitter" || status=$?
cat "$work/cancelled.err"
((status == 1))
grep -q "shards not finished" "$work/cancelled.err"
OUT=$work/cancelled PVSIM=$pvsim bash "$submit" 2 --cpus-per-task=1 >/dev/null 2>"$work/resumed.err"
grep -h "from earlier runs" "$work"/cancelled/logs/*.out | tail -3
# Every shard resumed from the episode it had recorded.
[[ $(grep -h " 1 from earlier runs" "$work"/cancelled/logs/*.out | wc -l) -eq 2 ]]
python3 "$compare" "$work/local" "$work/cancelled/merged"
echo "slurm sweep: merged results equal the local sweep, after a failed shard and after a cancel"
