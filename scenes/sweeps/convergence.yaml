# Convergence sweep: classical PVS, the thesis's LWT-PVS and pvsim's default LWT-PVS on the same random start offsets, from zero up to
# the thesis-1 magnitude (‖t‖ = 108.6 mm, rotation angle 46.4°, docs/cases.md), in five equal levels.
# The thesis camera (320×240, fx = fy = 870 px), Z* = 0.8 m; offsets in the object frame (docs/conventions.md),
# drawn rotations are θu vectors (pvsim sweep sets start.rotation = thetau). Free-flying camera and
# nominal light here; docs/sweeps.md gives the --set lines for dynamic mode and the varying light.
scene: scenes/ur10e_target.xml
target:
  texture: textures/chelsea.png
  depth: 0.8
start:
  frame: object
features:
  type: lwt
motion:
  mode: camera
lighting:
  preset: nominal
stop:
  max_iterations: 1000
sweep:
  translation_mm: [0, 110]
  rotation_deg: [0, 47]
  levels: 5
  controllers:
    # Classical PVS and the thesis's plain LWT-PVS as ViSP and the thesis run them: the sharp image
    # only, L at the current image, no registered start.
    - name: pvs
      set: {features.type: pvs, schedule.blur_sigma_px: [0], features.interaction: current, control.gains: visp, schedule.registration: false}
    - name: lwt-thesis
      set: {features.type: lwt, schedule.blur_sigma_px: [0], features.interaction: current, control.gains: visp, schedule.registration: false}
    # pvsim's default LWT-PVS: a registered start, then the same features annealed through the
    # Gaussian scale space, L the mean of the current and desired images', its adaptive gains.
    - name: lwt
      set: {features.type: lwt}
