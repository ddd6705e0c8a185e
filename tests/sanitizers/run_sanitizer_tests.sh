#!/usr/bin/env bash
# The sanitizer job (ctest tests sanitizers.build and sanitizers.tests, label extended-sanitizers): an AddressSanitizer + UBSan
# tree of pvsim (-DPVSIM_SANITIZE=ON) in BUILD_DIR, and its unit tests and fuzz corpus replay run there.
#   run_sanitizer_tests.sh build SOURCE_DIR BUILD_DIR
#     configures and builds the tree: -O1, no benchmark, no Python module, and no closed-loop episode
#     tests (-DPVSIM_EPISODE_TESTS=OFF; the Release tree runs those).
#   run_sanitizer_tests.sh test SOURCE_DIR BUILD_DIR
#     runs that tree's tests on every core in one ctest: its tests share one temporary folder, which
#     that ctest empties before them and checks after them (two ctests on one tree would each see the
#     other's files, and one's setup would remove files the other's tests were using).
set -euo pipefail
step=$1
source_dir=$2
build_dir=$3

if [[ $step == build ]]; then
  # -O1 (with NDEBUG, as in Release): instrumented code compiles in about half the time of -O3 and
  # its tests still run fast; -g1 gives line numbers in the reports.
  flags="-O1 -g1 -DNDEBUG"
  configure=(-S "$source_dir" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$flags" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$flags"
    -DPVSIM_SANITIZE=ON -DPVSIM_EPISODE_TESTS=OFF -DPVSIM_EXTENDED_TESTS=OFF)
  # ccache, when installed, makes a rebuild after a small change take seconds; it is not required.
  if command -v ccache >/dev/null; then
    configure+=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$source_dir}
  fi
  mkdir -p "$build_dir"
  echo "sanitizers: configuring $build_dir"
  cmake "${configure[@]}" >"$build_dir/configure.log" 2>&1 ||
    { cat "$build_dir/configure.log"; echo "sanitizers: configure failed"; exit 1; }
  echo "sanitizers: building (log in $build_dir/build.log)"
  if ! cmake --build "$build_dir" -j "$(nproc)" >"$build_dir/build.log" 2>&1; then
    grep -E 'error|Error' "$build_dir/build.log" | head -40
    echo "sanitizers: build failed, full log in $build_dir/build.log"
    exit 1
  fi
  exit 0
fi

[[ $step == test ]] || { echo "usage: run_sanitizer_tests.sh build|test SOURCE_DIR BUILD_DIR"; exit 2; }
# Any finding ends the test that made it. Leaks are checked; the few inside third-party libraries
# that pvsim cannot free are suppressed by name (tests/sanitizers/lsan.supp), never pvsim's own.
export ASAN_OPTIONS=halt_on_error=1:abort_on_error=0:detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=1:check_initialization_order=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=suppressions=$source_dir/tests/sanitizers/lsan.supp:print_suppressions=0
echo "sanitizers: the unit tests and the fuzz corpus under ASan + UBSan"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
