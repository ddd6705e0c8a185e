pvsim_stage(vision DEPS pvsim_core)
