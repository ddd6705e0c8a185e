pvsim_stage(world DEPS pvsim_core mujoco::mujoco urdfdom::urdfdom_model urdfdom::urdfdom_world assimp::assimp ${OpenCV_LIBS})
