# pvsim: photometric visual servoing of a simulated 6-DoF arm (MuJoCo + OSMesa).
cmake_minimum_required(VERSION 3.22)
project(pvsim VERSION 0.1.0 LANGUAGES C CXX)

include(cmake/PvsimOptions.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# The mujoco CMake target names /usr/include/libqhull_r, hence libqhull-dev in tools/setup.sh.
find_package(mujoco REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(PNG REQUIRED)  # target textures are decoded by libpng itself (world/texture_image.cc)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# The video's encoder (libx264 through libavcodec, so that its preset can be chosen).
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)
find_package(Threads REQUIRED)

include(CTest)
add_subdirectory(src)
# The Python module is not built into sanitized trees (it would need the ASan runtime preloaded).
if(NOT PVSIM_SANITIZE)
  add_subdirectory(python)
endif()

# `cmake --install`: the stage libraries and their public headers (pvsim_stage), the data that specs
# name, and the CMake package pvsimConfig.cmake (docs/library.md).
if(NOT PVSIM_SANITIZE)
  include(CMakePackageConfigHelpers)
  set(PVSIM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/pvsim)
  set(PVSIM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pvsim)
  install(DIRECTORY scenes models textures DESTINATION ${PVSIM_INSTALL_DATADIR})
  install(EXPORT pvsimTargets NAMESPACE pvsim:: DESTINATION ${PVSIM_INSTALL_CMAKEDIR})
  configure_package_config_file(cmake/pvsimConfig.cmake.in ${PROJECT_BINARY_DIR}/pvsimConfig.cmake
    INSTALL_DESTINATION ${PVSIM_INSTALL_CMAKEDIR} PATH_VARS PVSIM_INSTALL_DATADIR)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/pvsimConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/pvsimConfig.cmake ${PROJECT_BINARY_DIR}/pvsimConfigVersion.cmake
    DESTINATION ${PVSIM_INSTALL_CMAKEDIR})
endif()

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()
