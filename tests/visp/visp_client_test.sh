#!/usr/bin/env bash
# The ctest test visp.client (label extended-visp): pvsim installed into a prefix inside BUILD_DIR,
# examples/visp_client built against it (ViSP 3.5's vpFeatureLuminance and vpServo as the law), and run
# on the small classical-PVS case in camera and in dynamic mode. Each episode must pass its criteria;
# in camera mode its iterations must be within 10 % of `pvsim run`'s with pvsim's own law. Both counts
# are printed for each mode.
#   visp_client_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$1
build_dir=$2
work=$build_dir/visp_test
prefix=$work/prefix
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build_dir" --prefix "$prefix" >"$work/install.log"
cmake -S "$source_dir/examples/visp_client" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; echo "visp: the example's configure failed"; exit 1; }
cmake --build "$work/build" >"$work/build.log" 2>&1 ||
  { tail -40 "$work/build.log"; echo "visp: the example's build failed"; exit 1; }

status=0
for mode in camera dynamic; do
  spec=$source_dir/scenes/cases/small-pvs-$mode.yaml
  visp_line=$("$work/build/visp_client" "$spec" "$work/visp-$mode.csv" 2>/dev/null) || {
    echo "visp $mode: did not pass: $visp_line"; status=1; continue; }
  "$build_dir/pvsim" run "$spec" --quiet --out "$work/pvsim-$mode" >/dev/null 2>&1
  visp_iterations=$(sed -nE 's/.* after ([0-9]+) iterations.*/\1/p' <<<"$visp_line")
  pvsim_iterations=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["iterations"])' \
    "$work/pvsim-$mode/summary.json")
  echo "visp $mode: $visp_line (pvsim's own law: $pvsim_iterations iterations)"
  if [[ $mode == camera ]] && ((10 * visp_iterations > 11 * pvsim_iterations ||
    10 * visp_iterations < 9 * pvsim_iterations)); then
    echo "visp $mode: $visp_iterations iterations, not within 10 % of pvsim's $pvsim_iterations"
    status=1
  fi
done
exit $status
