pvsim_stage(world DEPS pvsim_core mujoco::mujoco ${OpenCV_LIBS} PNG::PNG INTERNAL_HEADERS arm_scene.h texture_image.h)
