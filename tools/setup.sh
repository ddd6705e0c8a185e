#!/usr/bin/env bash
# Installs the Debian packages pvsim needs (only the missing ones), then configures and builds Release.
# Usage: bash tools/setup.sh [--extended] [BUILD_DIR]   (default: build). Run as root on Debian 12.
# --extended also installs what the extended tests need and configures with -DPVSIM_EXTENDED_TESTS=ON
# (ctest -L extended: the sanitizer job, the one-node Slurm cluster, the ViSP client); without it, OFF.
# PVSIM_WITH_VISP=1 (implied by --extended) also installs ViSP 3.5's modules for the ViSP peer benchmark
# (BM_VispPeerIteration in pvsim_bench; test-only, so not installed by default).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
extended=OFF
if [[ ${1:-} == --extended ]]; then
  extended=ON
  PVSIM_WITH_VISP=1
  shift
fi
build_dir=${1:-"$here/build"}

packages=(
  build-essential cmake pkg-config git
  libmujoco-dev libqhull-dev libosmesa6-dev liburdfdom-dev libassimp-dev libeigen3-dev
  libopencv-dev libpng-dev libavformat-dev libavcodec-dev libavutil-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy python3-skimage
  python3-dev pybind11-dev python3-pytest
  ffmpeg parallel
)
if [[ $extended == ON ]]; then
  # Slurm 22.05 for the one-node cluster of tests/slurm (tools/slurm/local_cluster.sh).
  packages+=(slurmctld slurmd slurm-client munge)
  # ViSP's servo task for examples/visp_client (its feature module comes with PVSIM_WITH_VISP).
  packages+=(libvisp-vs-dev)
fi
if [[ ${PVSIM_WITH_VISP:-0} == 1 ]]; then
  # The modules BM_VispPeerIteration uses (cmake/PvsimVisp.cmake): vpImageSimulator and
  # vpSimulatorCamera (robot), vpFeatureLuminance (visual-features), vpImageIo (io). Not libvisp-dev,
  # which pulls in every ViSP module and about 110 packages.
  packages+=(libvisp-core-dev libvisp-io-dev libvisp-robot-dev libvisp-visual-features-dev)
fi

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if ((${#missing[@]} > 0)); then
  echo "setup: installing ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: missing packages and not root; run as root or install them: ${missing[*]}" >&2
    exit 2
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPVSIM_EXTENDED_TESTS=$extended >"$build_dir.configure.log" 2>&1 ||
  { cat "$build_dir.configure.log" >&2; echo "setup: configure failed" >&2; exit 1; }
if ! cmake --build "$build_dir" -j "$(nproc)" >"$build_dir/build.log" 2>&1; then
  grep -E 'error|Error' "$build_dir/build.log" | head -40 >&2
  echo "setup: build failed, full log in $build_dir/build.log" >&2
  exit 1
fi
rm -f "$build_dir.configure.log"
