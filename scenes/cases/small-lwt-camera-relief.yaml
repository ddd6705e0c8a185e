# Case small (docs/cases.md) on the relief scene (docs/camera.md#the-relief-scene): LWT-PVS, a
# free-flying camera, nominal lighting; boxes and a cylinder 1.5-9 cm high stand on the poster, so the
# target's depth in the desired view varies from 0.71 to 0.8 m while the interaction matrix assumes
# Z* = 0.8 m everywhere (features.depth: constant; `--set features.depth=rendered` uses the rendered depth).
scene: scenes/ur10e_relief.xml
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
stop:
  max_iterations: 1000
