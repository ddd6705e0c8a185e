#!/usr/bin/env bash
# Runs one pvsim sweep as N shards with GNU parallel on this machine, then merges them (docs/sweeps.md).
#
# Usage: tools/run_sweep_parallel.sh [-j PARALLEL] [-t THREADS] [-p PVSIM] [-q] SPEC TRIALS SEED SHARDS OUT
#                                    [-- ARGS...]
#
#   SPEC     sweep spec (YAML with a sweep: section)
#   TRIALS   trials of the whole sweep        SEED   seed of the draws
#   SHARDS   number of shards (pvsim sweep --shard i/SHARDS, i = 0 .. SHARDS-1)
#   OUT      output folder: OUT/shards/<i>/ holds shard i, OUT/merged/ the merged result set
#   -j       shards run at once (default: the number of cores)
#   -t       worker threads per shard, pvsim sweep --jobs (default 1)
#   -p       the pvsim binary (default: $PVSIM, else build/pvsim of this repo, else pvsim on PATH)
#   -q       quiet: no per-shard progress lines and summaries, no merged table
#   ARGS     passed on to every pvsim sweep, e.g. -- --set motion.mode=dynamic
#
# Rerunning the same command resumes: each shard skips its finished trials, and the merge is redone.
# Exit status: 0 when every shard finished and the merge is complete, 1 when a shard stopped early or
# trials are missing, 2 on bad input (from pvsim, or a usage error here).
set -euo pipefail

usage() {
  sed -n '4,16p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
parallel_jobs="$(nproc)"
threads=1
pvsim="${PVSIM:-}"
quiet=()
while getopts ":j:t:p:qh" option; do
  case "$option" in
    j) parallel_jobs="$OPTARG" ;;
    t) threads="$OPTARG" ;;
    p) pvsim="$OPTARG" ;;
    q) quiet=(--quiet) ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
[[ $# -ge 5 ]] || usage
spec="$1" trials="$2" seed="$3" shards="$4" out="$5"
shift 5
if [[ $# -gt 0 ]]; then
  [[ "$1" == "--" ]] || usage
  shift
fi
extra=("$@")

for number in "$parallel_jobs" "$threads" "$shards"; do
  if ! [[ "$number" =~ ^[1-9][0-9]*$ ]]; then
    echo "run_sweep_parallel.sh: expected a positive whole number, got '$number'" >&2
    exit 2
  fi
done
if [[ -z "$pvsim" ]]; then
  if [[ -x "$repo/build/pvsim" ]]; then pvsim="$repo/build/pvsim"; else pvsim="$(command -v pvsim || true)"; fi
fi
if [[ -z "$pvsim" || ! -x "$pvsim" ]]; then
  echo "run_sweep_parallel.sh: no pvsim binary (build it, or pass -p PVSIM)" >&2
  exit 2
fi
command -v parallel >/dev/null || { echo "run_sweep_parallel.sh: GNU parallel is not installed" >&2; exit 2; }

# Several shards share the cores: llvmpipe's own rasteriser threads would only compete with them, so
# each shard rasterises in its own thread (docs/sweeps.md).
export LP_NUM_THREADS="${LP_NUM_THREADS:-0}"
mkdir -p "$out/shards"

# -q keeps every argument whole (paths and --set values with spaces); --halt soon,fail=1 starts no
# new shard after one fails and lets the running ones finish, recording what they did.
joblog="$out/shards/.joblog"
rm -f "$joblog"
parallel -q --will-cite --halt soon,fail=1 -j "$parallel_jobs" --line-buffer --tagstring 'shard {}' \
  --joblog "$joblog" \
  "$pvsim" sweep "$spec" --trials "$trials" --seed "$seed" --jobs "$threads" --shard "{}/$shards" \
  --out "$out/shards/{}" "${quiet[@]}" "${extra[@]}" ::: $(seq 0 $((shards - 1))) || true

# parallel's own status counts failed shards; the joblog's Exitval column (7) tells bad input (2) from
# a shard that stopped early (1) or was killed (Signal, column 8).
[[ -f "$joblog" ]] || exit 2
bad_input=$(awk -F'\t' 'NR > 1 && $7 == 2' "$joblog" | wc -l)
finished=$(awk -F'\t' 'NR > 1 && $7 == 0 && $8 == 0' "$joblog" | wc -l)
if [[ $bad_input -gt 0 ]]; then exit 2; fi
if [[ $finished -ne $shards ]]; then
  echo "run_sweep_parallel.sh: $((shards - finished)) of $shards shards did not finish; rerun the same command to resume" >&2
fi

shard_dirs=()
for ((i = 0; i < shards; ++i)); do
  if [[ -f "$out/shards/$i/sweep.json" ]]; then shard_dirs+=("$out/shards/$i"); fi
done
[[ ${#shard_dirs[@]} -gt 0 ]] || exit 1
merge_status=0
"$pvsim" merge "${shard_dirs[@]}" --out "$out/merged" "${quiet[@]}" || merge_status=$?
if [[ $merge_status -eq 2 ]]; then exit 2; fi
if [[ $finished -ne $shards || $merge_status -ne 0 ]]; then exit 1; fi
exit 0
