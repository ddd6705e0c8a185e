# Case thesis-1 (docs/cases.md): classical PVS (raw luminance), a free-flying camera (the thesis and ViSP set-up), nominal lighting.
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
control:
  # ViSP's schedule at half its gain (pvsim's default, every mode): λ = 15/s at T = 0.04 s, μ = 0.01
  # then 1e-4 from update 90 of each phase.
  gains: visp
  lambda: 15
schedule:
  # Classical PVS: the sharp image only, no scale space and no registered start.
  blur_sigma_px: [0]
  registration: false
motion:
  mode: camera
lighting:
  preset: nominal
stop:
  max_iterations: 1000
