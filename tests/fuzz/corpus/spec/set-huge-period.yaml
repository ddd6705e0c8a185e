
=====
control.period=1e12
motion.mode=dynamic
