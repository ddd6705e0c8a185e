#!/usr/bin/env bash
# Runs every case spec of scenes/cases with two pvsim builds and compares their log.csv byte for byte.
# Usage: bash tools/compare_case_logs.sh BEFORE_BIN AFTER_BIN [OUT_DIR] [-- --set key=value ...]
#   OUT_DIR (default: a new folder under /tmp) receives before/<case>/ and after/<case>/ run folders.
#   Arguments after `--` are passed to both runs (e.g. --set motion.timestep=0.001).
# Prints one line per case (identical / DIFFERENT / failed) and exits 1 when any case differs or a run
# fails, 0 when every log is byte-identical. CASES (a glob, default *) restricts the cases; with
# REUSE_BEFORE=1, a case whose OUT_DIR/before/<case>/log.csv exists is not run again with BEFORE_BIN.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if (($# < 2)); then
  echo "usage: $0 BEFORE_BIN AFTER_BIN [OUT_DIR] [-- pvsim run arguments]" >&2
  exit 2
fi
before_bin=$(realpath "$1")
after_bin=$(realpath "$2")
shift 2
out_dir=""
if (($# > 0)) && [[ $1 != "--" ]]; then
  out_dir=$1
  shift
fi
extra=()
if (($# > 0)) && [[ $1 == "--" ]]; then
  shift
  extra=("$@")
fi
[[ -n $out_dir ]] || out_dir=$(mktemp -d /tmp/compare_case_logs.XXXXXX)
mkdir -p "$out_dir"
for bin in "$before_bin" "$after_bin"; do
  [[ -x $bin ]] || { echo "not an executable: $bin" >&2; exit 2; }
done

total=0
same=0
for spec in "$here"/scenes/cases/${CASES:-*}.yaml; do
  name=$(basename "$spec" .yaml)
  total=$((total + 1))
  status=ok
  for side in before after; do
    bin=$before_bin
    [[ $side == after ]] && bin=$after_bin
    run_dir="$out_dir/$side/$name"
    if [[ $side == before && ${REUSE_BEFORE:-0} == 1 && -f $run_dir/log.csv ]]; then
      continue
    fi
    rm -rf "$run_dir"
    # Exit 1 (ran, failed its pass criteria) is a result like any other; 2 and above are failures.
    (cd "$here" && "$bin" run "$spec" --out "$run_dir" --quiet "${extra[@]}") >"$out_dir/$side-$name.txt" 2>&1
    rc=$?
    if ((rc > 1)) || [[ ! -f $run_dir/log.csv ]]; then
      status="failed ($side exit $rc, see $out_dir/$side-$name.txt)"
    fi
  done
  if [[ $status == ok ]]; then
    if cmp -s "$out_dir/before/$name/log.csv" "$out_dir/after/$name/log.csv"; then
      status=identical
      same=$((same + 1))
    else
      status="DIFFERENT ($(cmp "$out_dir/before/$name/log.csv" "$out_dir/after/$name/log.csv" | head -1))"
    fi
  fi
  printf '%-36s %s\n' "$name" "$status"
done
echo "$same/$total byte-identical (runs in $out_dir)"
((same == total))
