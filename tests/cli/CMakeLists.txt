# CLI tests run the pvsim binary (and tools/plot_run.py) as a user would, so each depends on pvsim.
set(run_video_LABELS episode_run)
set(report_LABELS episode_run)
set(plot_run_LABELS episode_run)
set(sweep_cli_LABELS episode_run)
set(imported_arm_LABELS episode_run)
pvsim_stage_tests(cli)
foreach(source ${test_sources})
  get_filename_component(file_name ${source} NAME_WE)
  if(TARGET cli_${file_name})  # not built when PVSIM_EPISODE_TESTS leaves it out
    add_dependencies(cli_${file_name} pvsim)
  endif()
endforeach()
