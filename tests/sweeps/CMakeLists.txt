# The sweep runner's test also sweeps the 7-joint arm, imported from URDF (tests/support/redundant_arm.h).
set(sweep_runner_LABELS episode_run)
set(sweep_runner_DEPS pvsim_import)
pvsim_stage_tests(sweeps)
