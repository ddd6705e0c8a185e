# Every spec key set to a value that differs from its default (spec loader tests).
seed: 42
scene: scenes/other_scene.xml     # not beside this file: found in the data directory
arm: ../../../models/ur10e/ur10e.xml  # relative to this file
arm_home: [-0.2945, -1.5959, 2.2021, -2.177, -1.5708, 1.2763]
arm_base:
  translation: [0.01, 0, 0]
  rpy_deg: [0, 0, 1]
camera:
  name: overview
  width: 640
  height: 480
  fovy_deg: 30
  psf_sigma_px: 1.5
  full_well_e: 10000
  gain: 1.5
  read_noise_gray: 2
  quantize: true
  latency_periods: 1
  frame_every_periods: 2
  distortion: [-0.2, 0.05, 0.001, -0.001, 0.01]
  desired_frames: 4
  undistort: true
  auto_gain_target: 120
  auto_gain_frames: 4
  exposure_s: 0.015
  exposure_subframes: 4
  readout_s: 0.02
  readout_bands: 6
target:
  texture: poster.png            # beside this file
  depth: 0.6
occluder:
  share: 0.25
  height_m: 0.2
  enter_s: 0.5
  slide_s: 2
  leave_s: 4
  gray: 0.6
start:
  translation: [0.03, 0.03, 0.10]
  rotation_deg: [-30, -25, 20]
  frame: camera
  rotation: thetau
features:
  type: pvs
  border: 12
  gradient: sobel
  depth: rendered
  interaction: desired
  levels: 3
  filter: cdf97
  subbands: [A3, H3, V1]
  weights: [2, 1, 0.5]
  normalize: true
  illumination: planar
  robust: tukey
  robust_min_scale: 0.5
  robust_refits: 1
control:
  law: gn
  gains: thesis
  lambda: 12
  mu: 0.001
  period: 0.02
  max_linear_speed: 0.1
  max_angular_speed_deg: 15
  chatter_damping: true
  latency_compensation: false
  noise_filter: off
motion:
  mode: kinematic
  timestep: 0.001
  servo: velocity
  gravity_compensation: false
  inertia_feedforward: false
  dls_damping: 0.05
  manipulability_threshold: 0.02
  clearance: 0.05
  clearance_gain: 3
lighting:
  preset: thesis-variation
  changes:
    - {light: key, field: diffuse, kind: ramp, start: 1, end: 3, from: [0.5, 0.5, 0.5], to: [0.65, 0.65, 0.65]}
    - {light: spot, field: pos, kind: sine, start: 0.5, amplitude: [0.1, 0, 0], period: 4}
    - {light: headlight, field: active, kind: step, start: 2, value: false}
    - {light: spot, field: cutoff, kind: step, value: 30}
  randomize:
    seed_offset: 7
    diffuse: [0.8, 1.2]
    ambient: [0.9, 1.1]
    specular: [0.5, 1.5]
    pos: [-0.05, 0.05]
    dir_deg: [0, 10]
    attenuation: [0.9, 1.1]
    cutoff_deg: [-5, 5]
    exponent: [0.5, 2]
schedule:
  blur_sigma_px: [12, 3, 0]
  switch_step_mm: 0.2
  switch_step_deg: 0.02
  switch_patience: 12
  stage_max_iterations: 300
  block_per_sigma: 0.5
  surround_ratio: 2.5
  late_gains_when_sharp: true
  normalize_contrast: true
  registration: false
stop:
  max_iterations: 250
  error_threshold: 0.5
  min_step_mm: 0.02
  min_step_deg: 0.002
  stagnation_window: 20
  stall_window: 150
  joint_limit_window: 40
  min_similarity: 0.7
  settle_correction_mm: 0.08
  settle_correction_deg: 0.007
  divergence_factor: 4
  min_coverage: 0.3
pass:
  translation_mm: 1
  rotation_deg: 0.1
video:
  width: 1280
  fps: 30
  every: 2
sweep:
  translation_mm: [10, 100]
  rotation_deg: [5, 40]
  levels: 4
  random_lighting: true
  controllers:
    - name: pvs
      set: {features.type: pvs}
    - name: lwt-normalized
      set:
        features:
          type: lwt
          normalize: true
        control.lambda: 20
