# pvsim resolved episode spec: every key, defaults filled in, paths absolute.
# source: scenes/sweeps/convergence.yaml
# --set target.texture=textures/astronaut.png
seed: 1
scene: "/work/main/scenes/ur10e_target.xml"
arm: ""
arm_home: []
arm_base:
  translation: [0, 0, 0]
  rpy_deg: [0, 0, 0]
camera:
  name: "wrist_camera"
  width: 320
  height: 240
  fovy_deg: 15.70662660395644
  psf_sigma_px: 2
  full_well_e: 0
  gain: 1
  read_noise_gray: 0
  quantize: false
  latency_periods: 0
  frame_every_periods: 1
  distortion: [0, 0, 0, 0, 0]
  desired_frames: 0
  undistort: false
  auto_gain_target: 0
  auto_gain_frames: 10
  exposure_s: 0
  exposure_subframes: 8
  readout_s: 0
  readout_bands: 8
target:
  texture: "/work/main/textures/astronaut.png"
  depth: 0.8
start:
  translation: [0.01, 0.01, 0.02]
  rotation_deg: [5, 5, 5]
  frame: object
  rotation: rxyz
occluder:
  share: 0
  height_m: 0.3
  enter_s: 1
  slide_s: 1
  leave_s: 0
  gray: 0.3
features:
  type: lwt
  border: 10
  gradient: visp7
  depth: constant
  interaction: mean
  levels: 2
  filter: cdf53
  subbands: [A2, H2, V2, D2, H1, V1, D1]
  weights: [1, 1, 1, 1, 1, 1, 1]
  normalize: false
  illumination: none
  robust: none
  robust_min_scale: 0.1
  robust_refits: 0
control:
  law: lm
  gains: adaptive
  lambda: 15
  mu: 0.01
  period: 0.04
  max_linear_speed: 0.25
  max_angular_speed_deg: 30
  chatter_damping: false
  latency_compensation: true
  noise_filter: auto
motion:
  mode: camera
  timestep: 0.002
  servo: position
  gravity_compensation: true
  inertia_feedforward: true
  dls_damping: 0.01
  manipulability_threshold: 0.01
  clearance: 0.06
  clearance_gain: 2
lighting:
  preset: nominal
  changes: []
  randomize:
    seed_offset: 0
    diffuse: [1, 1]
    ambient: [1, 1]
    specular: [1, 1]
    pos: [0, 0]
    dir_deg: [0, 0]
    attenuation: [1, 1]
    cutoff_deg: [0, 0]
    exponent: [1, 1]
schedule:
  blur_sigma_px: [48, 32, 24, 16, 8, 4, 0]
  switch_step_mm: 0.1
  switch_step_deg: 0.01
  switch_patience: 16
  stage_max_iterations: 250
  block_per_sigma: 1
  surround_ratio: 3
  late_gains_when_sharp: false
  normalize_contrast: false
  registration: true
stop:
  max_iterations: 1000
  error_threshold: 0
  min_step_mm: 0.005
  min_step_deg: 0.0005
  stagnation_window: 10
  stall_window: 100
  joint_limit_window: 100
  min_similarity: 0.99
  settle_correction_mm: 0.05
  settle_correction_deg: 0.005
  divergence_factor: 10
  min_coverage: 0.5
pass:
  translation_mm: 0.5
  rotation_deg: 0.05
video:
  width: 640
  fps: 25
  every: 1
sweep:
  translation_mm: [0, 110]
  rotation_deg: [0, 47]
  levels: 5
  random_lighting: false
  controllers:
    - name: "pvs"
      set:
        control.gains: visp
        features.interaction: current
        features.type: pvs
        schedule.blur_sigma_px: [0]
        schedule.registration: false
    - {name: "lwt-thesis", set: {control.gains: visp, features.interaction: current, features.type: lwt, schedule.blur_sigma_px: [0], schedule.registration: false}}
    - {name: "lwt", set: {features.type: lwt}}
