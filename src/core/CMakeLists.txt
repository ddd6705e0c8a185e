pvsim_stage(core DEPS Eigen3::Eigen)
