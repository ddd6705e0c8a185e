# Case thesis-1 (docs/cases.md): classical PVS (raw luminance), the UR10e with joint dynamics, the thesis's lighting variation (key light ×1.3, a moving spot).
# The thesis camera (320×240, fx = fy = 870 px), Z* = 0.8 m, start offset in the object frame (rxyz).
scene: scenes/ur10e_target.xml
target:
  texture: textures/chelsea.png
  depth: 0.8
start:
  translation: [0.03, 0.03, 0.10]
  rotation_deg: [-30, -25, 20]
  frame: object
  rotation: rxyz
features:
  type: pvs
  # ViSP's classical PVS: L at the current image (pvsim's default is the mean of I's and I*'s).
  interaction: current
  # pvsim's illumination compensation (beyond the thesis): a quintic gain field I ≈ g·I* is fitted
  # and divided out of each image first; without it every varying case fails (docs/RESULTS.md).
  illumination: quintic
control:
  # ViSP's schedule at half its gain: λ·T = 0.6 per update keeps the arm's servos out of torque limits.
  gains: visp
  lambda: 15
schedule:
  # Classical PVS: the sharp image only, no scale space and no registered start.
  blur_sigma_px: [0]
  registration: false
motion:
  mode: dynamic
lighting:
  preset: thesis-variation
stop:
  max_iterations: 1000
