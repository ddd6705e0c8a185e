set(episode_runner_LABELS episode_run)
set(episode_runner_TIMEOUT 600)
set(camera_model_episode_LABELS episode_run)
pvsim_stage_tests(episode)
