#!/usr/bin/env bash
# The sanitizer job (ctest test `sanitizers`): configures and builds an AddressSanitizer + UBSan tree of
# pvsim (-DPVSIM_SANITIZE=ON) in BUILD_DIR, then runs its unit tests and the fuzz corpus replay there:
# every test but the closed-loop episodes (label episode_run), which the Release tree runs.
# Usage: run_sanitizer_tests.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$1
build_dir=$2

configure=(-S "$source_dir" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPVSIM_SANITIZE=ON)
# ccache, when installed, makes a rebuild after a small change take seconds; it is not required.
if command -v ccache >/dev/null; then
  configure+=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$source_dir}
fi
echo "sanitizers: configuring $build_dir"
cmake "${configure[@]}" >"$build_dir.configure.log" 2>&1 ||
  { cat "$build_dir.configure.log"; echo "sanitizers: configure failed"; exit 1; }
echo "sanitizers: building (log in $build_dir/build.log)"
if ! cmake --build "$build_dir" -j "$(nproc)" >"$build_dir/build.log" 2>&1; then
  grep -E 'error|Error' "$build_dir/build.log" | head -40
  echo "sanitizers: build failed, full log in $build_dir/build.log"
  exit 1
fi

# Any finding ends the test that made it. Leaks are checked; the few inside the GL stack that pvsim
# cannot free are suppressed by name (tests/sanitizers/lsan.supp), never pvsim's own.
export ASAN_OPTIONS=halt_on_error=1:abort_on_error=0:detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=1:check_initialization_order=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=suppressions=$source_dir/tests/sanitizers/lsan.supp:print_suppressions=0
echo "sanitizers: running the unit tests and the fuzz corpus under ASan + UBSan"
ctest --test-dir "$build_dir" -LE episode_run --output-on-failure -j "$(nproc)"
