pvsim_stage(episode DEPS pvsim_control pvsim_vision pvsim_render yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(pvsim_episode PRIVATE PVSIM_VERSION_STRING="${PROJECT_VERSION}")
