# The closed loop of one episode: the loop, its stop rules, the log schema.
pvsim_stage(episode DEPS pvsim_spec pvsim_servo pvsim_render pvsim_control pvsim_vision pvsim_world)
