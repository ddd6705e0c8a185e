# Case small (docs/cases.md): classical PVS (raw luminance), the UR10e with joint dynamics, nominal lighting.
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
  type: pvs
  # ViSP's classical PVS: L at the current image (pvsim's default is the mean of I's and I*'s).
  interaction: current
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
  preset: nominal
stop:
  max_iterations: 1000
