pvsim_stage(control DEPS pvsim_world)
