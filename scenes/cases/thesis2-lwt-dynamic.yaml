# Case thesis-2 (docs/cases.md): LWT-PVS (cdf53, J = 2, all subbands), the UR10e with joint dynamics, nominal lighting.
# The thesis camera (320×240, fx = fy = 870 px), Z* = 0.8 m, start offset in the object frame (rxyz).
scene: scenes/ur10e_target.xml
target:
  texture: textures/chelsea.png
  depth: 0.8
start:
  translation: [0.05, -0.05, 0.30]
  rotation_deg: [-40, 35, 30]
  frame: object
  rotation: rxyz
features:
  type: lwt
control:
  # pvsim's default gains: λ = 15/s at T = 0.04 s; μ = 0.01 until the damped phase stalls, then 1e-4,
  # in each scale-space stage (docs/method.md#control-law).
  gains: adaptive
  lambda: 15
motion:
  mode: dynamic
lighting:
  preset: nominal
stop:
  max_iterations: 1000
