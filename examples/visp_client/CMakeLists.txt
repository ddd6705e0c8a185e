# An external project that drives a pvsim episode with ViSP 3.5's own luminance feature and servo task:
#   cmake -S examples/visp_client -B build-visp -DCMAKE_PREFIX_PATH=<pvsim's install prefix>
#   cmake --build build-visp && build-visp/visp_client [SPEC.yaml]
cmake_minimum_required(VERSION 3.22)
project(visp_client LANGUAGES CXX)

find_package(pvsim 0.1 REQUIRED)

# ViSP's core, visual_features and vs modules (Debian's libvisp-{core,visual-features,vs}-dev). Debian
# ships ViSP's own CMake package only in libvisp-dev, which pulls in every module, so the modules'
# headers and libraries are looked up directly.
find_path(VISP_INCLUDE_DIR visp3/vs/vpServo.h PATH_SUFFIXES ${CMAKE_LIBRARY_ARCHITECTURE} REQUIRED)
set(visp_libraries)
foreach(module core visual_features vs)
  find_library(VISP_${module}_LIBRARY visp_${module} REQUIRED)
  list(APPEND visp_libraries ${VISP_${module}_LIBRARY})
endforeach()

add_executable(visp_client visp_client.cc)
target_compile_features(visp_client PRIVATE cxx_std_17)
target_include_directories(visp_client SYSTEM PRIVATE ${VISP_INCLUDE_DIR})
target_link_libraries(visp_client PRIVATE pvsim::episode ${visp_libraries})
target_compile_definitions(visp_client PRIVATE PVSIM_DATA_DIR="${pvsim_DATA_DIR}")
