# Case small (docs/cases.md): LWT-PVS (cdf53, J = 2, all subbands), the UR10e with joint dynamics, the thesis's lighting variation (key light ×1.3, a moving spot).
# The thesis camera (320×240, fx = fy = 870 px), Z* = 0.8 m, start offset in the object frame (rxyz).
scene: scenes/ur10e_target.xml
target:
  texture: textures/chelsea.png
  depth: 0.8
start:
  translation: [0.01, 0.01, 0.02]
  rotation_deg: [5, 5, 5]
  frame: object
  rotation: rxyz
features:
  type: lwt
  # pvsim's illumination compensation (beyond the thesis): a quintic gain field I ≈ g·I* is fitted
  # and divided out of each image first; without it every varying case fails (docs/RESULTS.md).
  illumination: quintic
control:
  # pvsim's default gains: λ = 15/s at T = 0.04 s; μ = 0.01 until the damped phase stalls, then 1e-4,
  # in each scale-space stage (docs/method.md#control-law).
  gains: adaptive
  lambda: 15
motion:
  mode: dynamic
lighting:
  preset: thesis-variation
stop:
  max_iterations: 1000
