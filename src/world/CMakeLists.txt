pvsim_stage(world DEPS pvsim_core mujoco::mujoco ${OpenCV_LIBS})
