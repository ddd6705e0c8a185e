pvsim_stage(episode DEPS pvsim_core yaml-cpp)
