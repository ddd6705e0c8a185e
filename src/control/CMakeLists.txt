pvsim_stage(control DEPS pvsim_world INTERNAL_HEADERS camera_motion.h kinematic_motion.h)
