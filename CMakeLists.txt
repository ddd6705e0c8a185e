# pvsim: photometric visual servoing of a simulated 6-DoF arm (MuJoCo + OSMesa).
cmake_minimum_required(VERSION 3.22)
project(pvsim VERSION 0.1.0 LANGUAGES C CXX)

include(cmake/PvsimOptions.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# The mujoco CMake target names /usr/include/libqhull_r, hence libqhull-dev in tools/setup.sh.
find_package(mujoco REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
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
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()
