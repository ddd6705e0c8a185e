# ViSP 3.5, the optional, test-only dependency of the ViSP peer benchmark (tests/bench/visp_peer_bench.cc).
# pvsim_find_visp() defines the INTERFACE target pvsim_visp and sets PVSIM_VISP_FOUND when ViSP's core,
# io, robot and visual_features modules are installed (PVSIM_WITH_VISP=1 bash tools/setup.sh). Debian
# ships ViSP's CMake package (VISPConfig.cmake) only in libvisp-dev, which depends on every module (about
# 110 packages and upgrades of util-linux and glib), so when find_package(VISP) finds none the modules'
# libraries and headers are looked up directly: those of libvisp-{core,io,robot,visual-features}-dev.
# A function, because VISPConfig.cmake sets CMAKE_CXX_FLAGS (-fopenmp) and CMAKE_CXX_STANDARD for its
# caller's scope: here they stay local and reach no pvsim target.
function(pvsim_find_visp)
  set(modules core io robot visual_features)
  set(PVSIM_VISP_FOUND OFF PARENT_SCOPE)
  find_package(VISP 3.5 CONFIG QUIET COMPONENTS visp_core visp_io visp_robot visp_visual_features)
  if(VISP_FOUND)
    add_library(pvsim_visp INTERFACE)
    foreach(module ${modules})
      target_link_libraries(pvsim_visp INTERFACE visp_${module})
    endforeach()
    set(PVSIM_VISP_FOUND ON PARENT_SCOPE)
    message(STATUS "ViSP peer benchmark: on (find_package(VISP) in ${VISP_DIR})")
    return()
  endif()
  find_path(PVSIM_VISP_INCLUDE_DIR visp3/visual_features/vpFeatureLuminance.h
    PATH_SUFFIXES ${CMAKE_LIBRARY_ARCHITECTURE})
  set(libraries)
  set(missing)
  foreach(module ${modules})
    find_library(PVSIM_VISP_${module}_LIBRARY visp_${module})
    if(PVSIM_VISP_${module}_LIBRARY)
      list(APPEND libraries ${PVSIM_VISP_${module}_LIBRARY})
    else()
      list(APPEND missing visp_${module})
    endif()
  endforeach()
  set(version)
  if(PVSIM_VISP_INCLUDE_DIR)
    file(STRINGS ${PVSIM_VISP_INCLUDE_DIR}/visp3/core/vpConfig.h version REGEX "^#define VISP_VERSION [0-9]")
    string(REGEX MATCH "[0-9]+\\.[0-9]+" version "${version}")
  endif()
  if(missing OR NOT version VERSION_EQUAL 3.5)
    message(STATUS "ViSP peer benchmark: off (no ViSP 3.5 core, io, robot and visual_features; "
      "PVSIM_WITH_VISP=1 bash tools/setup.sh installs them)")
    return()
  endif()
  add_library(pvsim_visp INTERFACE)
  # ViSP's headers include OpenCV's and Eigen's, both already pvsim dependencies.
  target_include_directories(pvsim_visp SYSTEM INTERFACE ${PVSIM_VISP_INCLUDE_DIR})
  target_link_libraries(pvsim_visp INTERFACE ${libraries} ${OpenCV_LIBS} Eigen3::Eigen)
  set(PVSIM_VISP_FOUND ON PARENT_SCOPE)
  get_filename_component(folder ${PVSIM_VISP_core_LIBRARY} DIRECTORY)
  message(STATUS "ViSP peer benchmark: on (ViSP ${version}'s module libraries in ${folder})")
endfunction()
