pvsim_stage(control DEPS pvsim_vision pvsim_world)
