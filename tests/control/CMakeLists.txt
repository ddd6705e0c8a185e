# Control-stage tests: laws need no model; mapping and motions run on the repository's UR10e scene, and the
# N-joint ones on an arm imported from URDF (tests/support/redundant_arm.h).
set(motion_TIMEOUT 600)
set(allocation_DEPS pvsim_import)
set(motion_DEPS pvsim_import)
set(twist_to_joints_DEPS pvsim_import)
pvsim_stage_tests(control)
