pvsim_stage(core SOURCES errors.cc types.cc DEPS Eigen3::Eigen)
