# What a run writes: the run directory and its atomic files, the summary, the video.
pvsim_stage(outputs DEPS pvsim_episode pvsim_spec pvsim_render pvsim_world ${OpenCV_LIBS} PkgConfig::LIBAV nlohmann_json::nlohmann_json)
target_compile_definitions(pvsim_outputs PRIVATE PVSIM_VERSION_STRING="${PROJECT_VERSION}")
