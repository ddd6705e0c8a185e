# A sweep comparing four controllers on the same draws (spec loader tests).
sweep:
  translation_mm: [0, 60]
  controllers:
    - name: pvs
      set: {features.type: pvs}
    - name: lwt-3
      set: {features.levels: 3}
    - name: poster
      set: {target.texture: textures/chelsea.png, control.lambda: 5}
    - name: dimming
      set:
        lighting.changes:
          - {light: key, field: diffuse, kind: ramp, end: 2, from: [1, 1, 1], to: [0.5, 0.5, 0.5]}

=====
control.lambda=5
start.translation=[0.01,0,0]
features.levels=3
