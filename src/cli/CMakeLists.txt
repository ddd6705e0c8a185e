pvsim_stage(cli NOT_INSTALLED DEPS pvsim_sweeps pvsim_outputs pvsim_episode pvsim_spec pvsim_render pvsim_import CLI11::CLI11)
add_executable(pvsim main.cc)
target_link_libraries(pvsim PRIVATE pvsim_cli)
# The data directory (scenes, models, textures) is the source tree: pvsim runs from its build.
target_compile_definitions(pvsim PRIVATE PVSIM_DATA_DIR="${PROJECT_SOURCE_DIR}" PVSIM_VERSION="${PROJECT_VERSION}")
set_target_properties(pvsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
pvsim_warnings(pvsim)
