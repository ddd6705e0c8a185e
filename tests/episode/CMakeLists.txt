set(episode_runner_LABELS episode_run)
set(episode_runner_TIMEOUT 600)
pvsim_stage_tests(episode)
