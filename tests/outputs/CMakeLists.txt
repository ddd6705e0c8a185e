set(video_writer_LABELS episode_run)
pvsim_stage_tests(outputs)
