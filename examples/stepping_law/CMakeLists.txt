# An external project that links pvsim's installed package and steps an episode with a law of its own:
#   cmake -S examples/stepping_law -B build-example -DCMAKE_PREFIX_PATH=<pvsim's install prefix>
#   cmake --build build-example && build-example/stepping_law [SPEC.yaml]
cmake_minimum_required(VERSION 3.22)
project(stepping_law LANGUAGES CXX)

find_package(pvsim 0.1 REQUIRED)

add_executable(stepping_law stepping_law.cc)
target_compile_features(stepping_law PRIVATE cxx_std_17)
target_link_libraries(stepping_law PRIVATE pvsim::episode)
# Specs name their scene and texture relative to pvsim's data folder, installed with the package.
target_compile_definitions(stepping_law PRIVATE PVSIM_DATA_DIR="${pvsim_DATA_DIR}")
