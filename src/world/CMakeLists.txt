pvsim_stage(world DEPS pvsim_core mujoco::mujoco ${OpenCV_LIBS} INTERNAL_HEADERS arm_scene.h)
