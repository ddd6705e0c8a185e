pvsim_stage_tests(vision)
