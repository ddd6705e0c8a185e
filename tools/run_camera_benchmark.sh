#!/bin/bash
# The camera benchmark behind docs/RESULTS.md's camera section: levels 2-4 of the convergence sweep
# (44-110 mm, 18.8-47 deg: `--set sweep.levels=3` over those ranges of scenes/sweeps/convergence.yaml)
# under each effect of the camera model (docs/camera.md) at one to three strengths, for the default
# LWT-PVS's scale space alone, without the registered start (`lwt`), and classical PVS (`pvs`) and,
# where an effect has one, the stages with its remedy (`lwt-gain`, `lwt-robust`) or, under sensor
# noise, without the one they have (`lwt-unfiltered`). Each (effect, controller) is a sweep folder of its own,
# OUT/<effect>/<controller>/; the draws depend only on the seed, the ranges and the trial, so every
# folder holds the same starts. Rerunning resumes.
#
#   tools/run_camera_benchmark.sh [-p PVSIM] [-j JOBS] [-n STARTS] [-s SEED] [-e EFFECTS] [OUT]
#
#   -n   starts a level (default 30), -s the draws' seed (default 2612), -e effects (default: all of
#        them, in the order below); OUT defaults to docs/camera-benchmark.
#
# The folders in docs/camera-benchmark came from, on the shared 2-core machine:
#   nice -n 19 tools/run_camera_benchmark.sh -j 1 -e "clean"
#   tools/run_camera_benchmark.sh -j 2 -e "latency-1 latency-2 noise-r2-latency-1 noise-r1"
#   tools/run_camera_benchmark.sh -j 2 -n 20 -e "noise-r2 noise-r4"
#   nice -n 19 tools/run_camera_benchmark.sh -j 1 -n 20 -e "auto-gain occluder-20 occluder-40 distortion-0.2 distortion-0.6 distortion-0.6-undistort"
#   nice -n 19 tools/run_camera_benchmark.sh -j 1 -n 10 -e "motion-blur-20ms rolling-shutter-20ms"
# (the draws of a folder of fewer starts are the first of the others': trial k's draw depends only on
# the seed, the ranges and k). The sweep folders' trials.jsonl files are left out of the repository.
#
# Then `/usr/bin/python3 tools/make_results.py --no-run` regenerates docs/RESULTS.md and its figures.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pvsim=$root/build/pvsim
jobs=2
starts=30
seed=2612
effects="clean noise-r1 noise-r2 noise-r4 latency-1 latency-2 noise-r2-latency-1 auto-gain
         occluder-20 occluder-40 distortion-0.2 distortion-0.6 distortion-0.6-undistort
         motion-blur-20ms rolling-shutter-20ms"
while getopts "p:j:n:s:e:" option; do
  case $option in
    p) pvsim=$OPTARG ;;
    j) jobs=$OPTARG ;;
    n) starts=$OPTARG ;;
    s) seed=$OPTARG ;;
    e) effects=$OPTARG ;;
    *) sed -n '10,13p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
out=$(realpath -m "${1:-$root/docs/camera-benchmark}")
cd "$root"
spec=scenes/sweeps/convergence.yaml  # relative: sweep.json records it as given
levels_2_to_4=(--set sweep.levels=3 --set 'sweep.translation_mm=[44,110]' --set 'sweep.rotation_deg=[18.8,47]')
# Shot noise at a full well of 10 000 e-, 8-bit quantisation; the read noise (gray levels) follows.
sensor="--set camera.full_well_e=10000 --set camera.quantize=true --set camera.read_noise_gray="

# One controller's settings on top of the spec, as a sweep.controllers entry.
controller_entry() {
  case $1 in
    lwt) echo "{name: lwt, set: {features.type: lwt, schedule.registration: false}}" ;;
    pvs) echo "{name: pvs, set: {features.type: pvs, schedule.blur_sigma_px: [0], features.interaction: current, control.gains: visp, control.noise_filter: off, schedule.registration: false}}" ;;
    # The stages without their pose-error filter and with I* of one exposure (docs/camera.md).
    lwt-unfiltered) echo "{name: lwt-unfiltered, set: {features.type: lwt, control.noise_filter: off, camera.desired_frames: 1, schedule.registration: false}}" ;;
    # The stages dividing a global gain out of each image.
    lwt-gain) echo "{name: lwt-gain, set: {features.type: lwt, features.illumination: gain, schedule.registration: false}}" ;;
    # The stages with Tukey's weighting of the error.
    lwt-robust) echo "{name: lwt-robust, set: {features.type: lwt, features.robust: tukey, schedule.registration: false}}" ;;
    *) echo "$0: unknown controller '$1'" >&2; exit 2 ;;
  esac
}

# An effect's --set lines, then its controllers after a '|'.
effect_settings() {
  case $1 in
    clean) echo "| lwt pvs lwt-gain" ;;
    noise-r1) echo "${sensor}1 | lwt pvs lwt-unfiltered" ;;
    noise-r2) echo "${sensor}2 | lwt pvs lwt-unfiltered" ;;
    noise-r4) echo "${sensor}4 | lwt pvs lwt-unfiltered" ;;
    latency-1) echo "--set camera.latency_periods=1 | lwt pvs" ;;
    latency-2) echo "--set camera.latency_periods=2 | lwt pvs" ;;
    noise-r2-latency-1) echo "${sensor}2 --set camera.latency_periods=1 | lwt pvs lwt-unfiltered" ;;
    distortion-0.2) echo "--set camera.distortion=[-0.2,0,0,0,0] | lwt pvs" ;;
    distortion-0.6) echo "--set camera.distortion=[-0.6,0,0,0,0] | lwt pvs" ;;
    distortion-0.6-undistort) echo "--set camera.distortion=[-0.6,0,0,0,0] --set camera.undistort=true | lwt pvs" ;;
    auto-gain) echo "--set camera.auto_gain_target=128 | lwt pvs lwt-gain" ;;
    occluder-20) echo "--set occluder.share=0.2 | lwt lwt-robust pvs" ;;
    occluder-40) echo "--set occluder.share=0.4 | lwt lwt-robust pvs" ;;
    motion-blur-20ms) echo "--set camera.exposure_s=0.02 --set camera.exposure_subframes=4 | lwt pvs" ;;
    rolling-shutter-20ms) echo "--set camera.readout_s=0.02 --set camera.readout_bands=8 | lwt pvs" ;;
    *) echo "$0: -e: unknown effect '$1' (expected one of: clean noise-r1 noise-r2 noise-r4 latency-1 latency-2 noise-r2-latency-1 distortion-0.2 distortion-0.6 distortion-0.6-undistort auto-gain occluder-20 occluder-40 motion-blur-20ms rolling-shutter-20ms)" >&2; exit 2 ;;
  esac
}

trials=$((3 * starts))
for effect in $effects; do
  settings=$(effect_settings "$effect")
  read -r -a effect_set <<<"${settings%%|*}"
  for controller in ${settings#*|}; do
    entry=$(controller_entry "$controller")
    echo "== $effect $controller" >&2
    "$pvsim" sweep "$spec" --trials "$trials" --seed "$seed" --jobs "$jobs" --quiet \
      --out "$out/$effect/$controller" "${levels_2_to_4[@]}" \
      --set "sweep.controllers=[$entry]" ${effect_set[@]+"${effect_set[@]}"}
  done
done
