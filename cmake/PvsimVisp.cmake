# ViSP 3.5, the optional, test-only dependency of the ViSP peer benchmark (tests/bench/visp_peer_bench.cc).
# Defines the INTERFACE target pvsim_visp and sets PVSIM_VISP_FOUND when ViSP's core, io, robot and
# visual_features modules are installed (PVSIM_WITH_VISP=1 bash tools/setup.sh). Debian ships ViSP's CMake
# package (VISPConfig.cmake) only in libvisp-dev, which depends on every module (about 110 packages and
# upgrades of util-linux and glib), so when find_package(VISP) finds none the modules' libraries and
# headers are looked up directly: those of libvisp-{core,io,robot,visual-features}-dev.
set(pvsim_visp_modules core io robot visual_features)
set(PVSIM_VISP_FOUND OFF)
find_package(VISP 3.5 CONFIG QUIET COMPONENTS visp_core visp_io visp_robot visp_visual_features)
if(VISP_FOUND)
  add_library(pvsim_visp INTERFACE)
  foreach(module ${pvsim_visp_modules})
    target_link_libraries(pvsim_visp INTERFACE visp_${module})
  endforeach()
  set(PVSIM_VISP_FOUND ON)
  set(pvsim_visp_from "find_package(VISP) in ${VISP_DIR}")
else()
  find_path(PVSIM_VISP_INCLUDE_DIR visp3/visual_features/vpFeatureLuminance.h
    PATH_SUFFIXES ${CMAKE_LIBRARY_ARCHITECTURE})
  set(pvsim_visp_libraries)
  set(pvsim_visp_missing)
  foreach(module ${pvsim_visp_modules})
    find_library(PVSIM_VISP_${module}_LIBRARY visp_${module})
    if(PVSIM_VISP_${module}_LIBRARY)
      list(APPEND pvsim_visp_libraries ${PVSIM_VISP_${module}_LIBRARY})
    else()
      list(APPEND pvsim_visp_missing visp_${module})
    endif()
  endforeach()
  if(PVSIM_VISP_INCLUDE_DIR AND NOT pvsim_visp_missing)
    file(STRINGS ${PVSIM_VISP_INCLUDE_DIR}/visp3/core/vpConfig.h pvsim_visp_version
      REGEX "^#define VISP_VERSION [0-9]")
    string(REGEX MATCH "[0-9]+\\.[0-9]+" pvsim_visp_version "${pvsim_visp_version}")
    if(pvsim_visp_version VERSION_EQUAL 3.5)
      add_library(pvsim_visp INTERFACE)
      # ViSP's headers include OpenCV's and Eigen's, both already pvsim dependencies.
      target_include_directories(pvsim_visp SYSTEM INTERFACE ${PVSIM_VISP_INCLUDE_DIR})
      target_link_libraries(pvsim_visp INTERFACE ${pvsim_visp_libraries} ${OpenCV_LIBS} Eigen3::Eigen)
      set(PVSIM_VISP_FOUND ON)
      get_filename_component(pvsim_visp_folder ${PVSIM_VISP_core_LIBRARY} DIRECTORY)
      set(pvsim_visp_from "ViSP ${pvsim_visp_version}'s module libraries in ${pvsim_visp_folder}")
    endif()
  endif()
endif()
if(PVSIM_VISP_FOUND)
  message(STATUS "ViSP peer benchmark: on (${pvsim_visp_from})")
else()
  message(STATUS "ViSP peer benchmark: off (no ViSP 3.5 core, io, robot and visual_features; "
    "PVSIM_WITH_VISP=1 bash tools/setup.sh installs them)")
endif()
