# The default episode: small case with the thesis camera (320×240, fx = fy = 870 px), LWT-PVS,
# the arm in dynamic mode, nominal lighting. `pvsim run` without a spec runs the same episode.
seed: 1
scene: scenes/ur10e_target.xml
camera:
  name: wrist_camera
  width: 320
  height: 240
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
motion:
  mode: dynamic
lighting:
  preset: nominal
