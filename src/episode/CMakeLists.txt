pvsim_stage(episode DEPS pvsim_control yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(pvsim_episode PRIVATE PVSIM_VERSION_STRING="${PROJECT_VERSION}")
