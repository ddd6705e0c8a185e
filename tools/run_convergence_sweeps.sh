#!/bin/bash
# Runs the convergence sweeps behind docs/RESULTS.md (PVS, the thesis's LWT-PVS and the default LWT-PVS on the
# same draws): camera mode on chelsea at 100 trials per level under nominal light and 20 under varying
# light, on astronaut and procedural at 10, the dynamic arm on chelsea at 5; into
# OUT/<mode>-<light>-<texture>/. Rerunning resumes them. About 25 min on 2 cores, 10 of them the
# varying light's 100 trials.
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

sweep() {
  local name=$1 trials=$2
  shift 2
  "$pvsim" sweep "$spec" --trials "$trials" --seed 1 --jobs "$jobs" --out "$out/$name" "$@"
}
cd "$root"
sweep camera-nominal-chelsea 500
sweep camera-nominal-astronaut 50 --set target.texture=textures/astronaut.png
sweep camera-nominal-procedural 50 --set target.texture=textures/procedural.png
sweep camera-varying-chelsea 100 "${varying[@]}"
sweep dynamic-nominal-chelsea 25 --set motion.mode=dynamic
