# The closed loop of one episode: the loop, the scenario, the outcome and result, the log schema.
pvsim_stage(episode DEPS pvsim_spec pvsim_servo pvsim_render pvsim_control pvsim_vision pvsim_world)
