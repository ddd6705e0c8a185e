#!/bin/bash
# Runs the four PVS / LWT-PVS convergence sweeps behind docs/RESULTS.md (camera and dynamic modes, nominal and
# varying light), 100 trials per level, into OUT/<mode>-<light>/; rerunning resumes them.
#
#   tools/run_convergence_sweeps.sh [-p PVSIM] [-j JOBS] [OUT]      (OUT defaults to docs/sweeps)
#
# Then `/usr/bin/python3 tools/make_results.py --no-run` regenerates docs/RESULTS.md and the figure.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pvsim=$root/build/pvsim
jobs=2
while getopts "p:j:" option; do
  case $option in
    p) pvsim=$OPTARG ;;
    j) jobs=$OPTARG ;;
    *) echo "usage: $0 [-p PVSIM] [-j JOBS] [OUT]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
out=$(realpath -m "${1:-$root/docs/sweeps}")
spec=scenes/sweeps/convergence.yaml  # relative: sweep.json records it as given
varying=(--set lighting.preset=thesis-variation --set features.illumination=cubic)
dynamic=(--set motion.mode=dynamic --set control.lambda=15)

sweep() {
  local name=$1
  shift
  "$pvsim" sweep "$spec" --trials 500 --seed 1 --jobs "$jobs" --out "$out/$name" "$@"
}
cd "$root"
sweep camera-nominal
sweep camera-varying "${varying[@]}"
sweep dynamic-nominal "${dynamic[@]}"
sweep dynamic-varying "${dynamic[@]}" "${varying[@]}"
