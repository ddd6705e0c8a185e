#!/bin/bash
# The texture benchmark behind docs/RESULTS.md's per-texture table: the convergence sweep's two hardest
# levels (66-110 mm, 28.2-47 deg: levels 3 and 4 of scenes/sweeps/convergence.yaml) on every committed
# target texture, under nominal and varying light, in camera mode (and dynamic mode on a subset), with up
# with four controllers on the same draws: the default LWT-PVS (`lwt`: a registered start, then the
# scale space), PVS's pixels through the same (`pvs-scale-space`), the default's scale space alone
# without the registered start (`lwt-stages`) and classical PVS (`pvs`); more with -c. Each (mode,
# light, texture, controller) is a sweep
# folder of its own, OUT/<mode>-<light>-<texture>/<controller>/; the draws depend only on the seed, the
# ranges and the trial, so the folders of one texture hold the same starts. Rerunning resumes.
#
#   tools/run_texture_benchmark.sh [-p PVSIM] [-j JOBS] [-n STARTS] [-s SEED] [-l LIGHTS] [-m MODES]
#                                  [-c CONTROLLERS] [-t TEXTURES] [-d DYNAMIC_TEXTURES] [-e DYNAMIC_STARTS]
#                                  [OUT]
#
#   -n   starts a level (default 40), -s the draws' seed (default 2612), -l lights (default
#        "nominal varying"), -m modes (default "camera dynamic"), -c controllers (default
#        "lwt pvs-scale-space lwt-stages pvs"), -t textures (default: every textures/*.png), -d the dynamic mode's
#        textures (default "chelsea text-page brick"), -e the dynamic mode's starts a level (default 20);
#        OUT defaults to docs/texture-benchmark. Nice it: `nice -n 19 tools/run_texture_benchmark.sh`.
#
# Then `/usr/bin/python3 tools/make_results.py --no-run` regenerates docs/RESULTS.md and its figures.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pvsim=$root/build/pvsim
jobs=2
starts=40
seed=2612
lights="nominal varying"
modes="camera dynamic"
controllers="lwt pvs-scale-space lwt-stages pvs"
textures=""
dynamic_textures="chelsea text-page brick"
dynamic_starts=20
while getopts "p:j:n:s:l:m:c:t:d:e:" option; do
  case $option in
    p) pvsim=$OPTARG ;;
    j) jobs=$OPTARG ;;
    n) starts=$OPTARG ;;
    s) seed=$OPTARG ;;
    l) lights=$OPTARG ;;
    m) modes=$OPTARG ;;
    c) controllers=$OPTARG ;;
    t) textures=$OPTARG ;;
    d) dynamic_textures=$OPTARG ;;
    e) dynamic_starts=$OPTARG ;;
    *) sed -n '12,14p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
out=$(realpath -m "${1:-$root/docs/texture-benchmark}")
cd "$root"
if [ -z "$textures" ]; then
  textures=$(for file in textures/*.png; do basename "$file" .png; done)
fi
spec=scenes/sweeps/convergence.yaml  # relative: sweep.json records it as given
hard_levels=(--set sweep.levels=2 --set 'sweep.translation_mm=[66,110]' --set 'sweep.rotation_deg=[28.2,47]')

# One controller's settings on top of the spec, as a sweep.controllers entry.
controller_entry() {
  case $1 in
    # The default: a registered start, then the scale space; and PVS's pixels through the same.
    lwt) echo "{name: lwt, set: {features.type: lwt}}" ;;
    pvs-scale-space) echo "{name: pvs-scale-space, set: {features.type: pvs}}" ;;
    # The default's scale space alone, from its first stage, without the registered start.
    lwt-stages) echo "{name: lwt-stages, set: {features.type: lwt, schedule.registration: false}}" ;;
    pvs) echo "{name: pvs, set: {features.type: pvs, schedule.blur_sigma_px: [0], features.interaction: current, control.gains: visp, schedule.registration: false}}" ;;
    # The scale space alone with contrast-normalised coarse stages (zero-mean normalised cost).
    lwt-normalized) echo "{name: lwt-normalized, set: {features.type: lwt, schedule.normalize_contrast: true, schedule.registration: false}}" ;;
    # The scale space alone with ViSP's gain schedule (its switch at the fixed update 90).
    lwt-visp) echo "{name: lwt-visp, set: {features.type: lwt, control.gains: visp, schedule.registration: false}}" ;;
    # The scale space alone with the plane estimated online for L's depth, and with the renderer's
    # true depth.
    lwt-estimated-depth) echo "{name: lwt-estimated-depth, set: {features.type: lwt, features.depth: estimated, schedule.registration: false}}" ;;
    lwt-rendered-depth) echo "{name: lwt-rendered-depth, set: {features.type: lwt, features.depth: rendered, schedule.registration: false}}" ;;
    *) echo "$0: -c: unknown controller '$1' (expected lwt, pvs-scale-space, lwt-stages, pvs, lwt-normalized, lwt-visp, lwt-estimated-depth or lwt-rendered-depth)" >&2; exit 2 ;;
  esac
}

light_args() {
  case $1 in
    nominal) ;;
    varying) echo "--set lighting.preset=thesis-variation --set features.illumination=quintic" ;;
    *) echo "$0: -l: unknown light '$1' (expected nominal or varying)" >&2; exit 2 ;;
  esac
}

for mode in $modes; do
  mode_textures=$textures
  trials=$((2 * starts))
  if [ "$mode" = dynamic ]; then
    mode_textures=$dynamic_textures
    trials=$((2 * dynamic_starts))
  elif [ "$mode" != camera ]; then
    echo "$0: -m: unknown mode '$mode' (expected camera or dynamic)" >&2
    exit 2
  fi
  for light in $lights; do
    read -r -a light_set <<<"$(light_args "$light")"
    for texture in $mode_textures; do
      if [ ! -f "textures/$texture.png" ]; then
        echo "$0: -t: textures/$texture.png: file not found" >&2
        exit 2
      fi
      for controller in $controllers; do
        entry=$(controller_entry "$controller")
        echo "== $mode $light $texture $controller" >&2
        "$pvsim" sweep "$spec" --trials "$trials" --seed "$seed" --jobs "$jobs" --quiet \
          --out "$out/$mode-$light-$texture/$controller" "${hard_levels[@]}" \
          --set "target.texture=textures/$texture.png" --set "motion.mode=$mode" \
          --set "sweep.controllers=[$entry]" "${light_set[@]}"
      done
    done
  done
done
