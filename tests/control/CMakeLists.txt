# Control-stage tests: laws need no model; mapping and motions run on the repository's UR10e scene.
set(motion_TIMEOUT 600)
pvsim_stage_tests(control)
