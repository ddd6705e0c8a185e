features:
  type: pvs

=====
motion.mode=camera
features.border=0
