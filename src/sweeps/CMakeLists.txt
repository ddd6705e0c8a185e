# Monte-Carlo sweeps: draws, the worker pool, trial records, statistics, merge and the sweep directory.
pvsim_stage(sweeps DEPS pvsim_outputs pvsim_episode pvsim_spec pvsim_render pvsim_world nlohmann_json::nlohmann_json
  INTERNAL_HEADERS worker_processes.h)
target_compile_definitions(pvsim_sweeps PRIVATE PVSIM_VERSION_STRING="${PROJECT_VERSION}")
