# Case small (docs/cases.md) with a moving occluder (docs/camera.md#the-moving-occluder): LWT-PVS,
# a free-flying camera, nominal lighting; a gray plate 0.3 m above the target slides in from the
# image's left between 1 and 2 s and then covers 30 % of the desired view until the end.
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
control:
  gains: adaptive
  lambda: 15
motion:
  mode: camera
lighting:
  preset: nominal
occluder:
  share: 0.3
  height_m: 0.3
  enter_s: 1.0
  slide_s: 1.0
stop:
  max_iterations: 1000
