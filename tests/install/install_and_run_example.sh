#!/usr/bin/env bash
# The ctest test install.stepping_law: `cmake --install` of BUILD_DIR into a prefix inside it, the
# installed headers checked (none of the stages' internal headers, and every pvsim header an installed
# header includes is installed too), then examples/stepping_law configured with nothing but
# CMAKE_PREFIX_PATH, built, and run: its episode, stepped by its own law, must pass.
#   install_and_run_example.sh SOURCE_DIR BUILD_DIR "INTERNAL_HEADERS"
set -euo pipefail
source_dir=$1
build_dir=$2
internal_headers=$3
work=$build_dir/install_test
prefix=$work/prefix
rm -rf "$work"
mkdir -p "$work"

cmake --install "$build_dir" --prefix "$prefix" >"$work/install.log"
include_root=$prefix/include/pvsim
for header in ${internal_headers//;/ }; do
  if [[ -e $include_root/$header ]]; then
    echo "install: the internal header $header was installed"
    exit 1
  fi
done
installed=$(cd "$include_root" && find . -name '*.h' | sed 's|^\./||' | sort)
echo "install: $(wc -l <<<"$installed") headers in $include_root"
missing=0
while read -r header; do
  while read -r included; do
    if [[ ! -e $include_root/$included ]]; then
      echo "install: $header includes $included, which is not installed"
      missing=1
    fi
  done < <(grep -oE '^#include "[a-z_]+/[a-z0-9_]+\.h"' "$include_root/$header" | sed -E 's/#include "(.*)"/\1/')
done <<<"$installed"
((missing == 0)) || exit 1

example_build=$work/stepping_law
cmake -S "$source_dir/examples/stepping_law" -B "$example_build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; echo "install: the example's configure failed"; exit 1; }
cmake --build "$example_build" >"$work/build.log" 2>&1 ||
  { tail -40 "$work/build.log"; echo "install: the example's build failed"; exit 1; }
# The example found pvsim in the prefix, not in the build tree.
grep -q "pvsim_DIR:PATH=$prefix/" "$example_build/CMakeCache.txt" ||
  { grep pvsim_DIR "$example_build/CMakeCache.txt"; echo "install: pvsim not found in $prefix"; exit 1; }
output=$("$example_build/stepping_law")
echo "$output"
[[ $output == *"passed yes"* ]]
