# Vision tests; the rendered finite-difference test also needs the arm, the scene and the renderer.
set(interaction_render_DEPS pvsim_render)
set(interaction_render_TIMEOUT 600)
set(plane_registration_DEPS pvsim_render)
pvsim_stage_tests(vision)
