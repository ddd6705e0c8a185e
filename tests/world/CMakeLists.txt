# World tests; the N-joint ones import their arm from URDF (tests/support/redundant_arm.h).
set(world_DEPS pvsim_import)
set(inverse_kinematics_DEPS pvsim_import)
pvsim_stage_tests(world)
