# The servo: the features of each scale-space stage, the illumination compensation, the scale schedule
# and the control law behind one object fed one image per iteration, and the stop rules that judge it.
pvsim_stage(servo DEPS pvsim_control pvsim_vision)
