# Compiler settings shared by every pvsim target: C++17, warnings as errors on our code only.
include(GNUInstallDirs)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -march is left at the distribution default so that binaries and results do not depend on the host CPU.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# The stage libraries are also linked into the Python module (python/), a shared object: position-
# independent code, without semantic interposition so that calls inside a library still inline as in
# the -fPIE default.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-semantic-interposition>)

# Instrumented builds (docs/reliability.md): PVSIM_SANITIZE builds everything with AddressSanitizer and
# UndefinedBehaviorSanitizer (the `sanitizers` test builds such a tree); PVSIM_FUZZ (clang only) adds
# libFuzzer's coverage instrumentation and builds tests/fuzz/ as fuzzers instead of replay drivers.
option(PVSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PVSIM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies PVSIM_SANITIZE)" OFF)
if(PVSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PVSIM_FUZZ needs clang (libFuzzer): -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(PVSIM_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(PVSIM_SANITIZE)
  # Every UBSan finding is fatal, so that a test or a fuzzer fails on it instead of printing it.
  set(pvsim_sanitizer_flags -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${pvsim_sanitizer_flags})
  add_link_options(${pvsim_sanitizer_flags})
endif()

# Applies pvsim's warning policy to one of our own targets.
function(pvsim_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  # Errors under GCC, the compiler of every build but the fuzzers'; clang's -Wpedantic also flags
  # GNU extensions pvsim relies on (`, ##__VA_ARGS__`), so clang only warns.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Werror -Wno-error=deprecated-declarations)
  else()
    target_compile_options(${target} PRIVATE -Wno-gnu-zero-variadic-macro-arguments)
  endif()
  if(PVSIM_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12's -Wmaybe-uninitialized misfires inside std::regex once ASan instruments it.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()

# Declares the static library of one stage, src/<stage>/, linked to the stages it may see.
# Sources are every src/<stage>/*.cc, so adding a file needs no CMake edit. Unless NOT_INSTALLED, the
# library is installed as pvsim::<stage> (cmake/pvsimConfig.cmake.in) with every src/<stage>/*.h but
# the INTERNAL_HEADERS, those that no other stage's header or code includes; the names of those go to
# the global property PVSIM_INTERNAL_HEADERS (the install test checks none is installed).
function(pvsim_stage stage)
  cmake_parse_arguments(ARG "NOT_INSTALLED" "" "DEPS;INTERNAL_HEADERS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${stage}/*.cc)
  list(FILTER sources EXCLUDE REGEX "/main\\.cc$")  # an executable's entry point, not library code
  add_library(pvsim_${stage} STATIC ${sources})
  # Each stage publishes only its own folder (as a link named after it), so that including a header of a
  # stage that is not linked, such as a later one, fails to compile.
  set(stage_root ${PROJECT_BINARY_DIR}/stage_include/${stage})
  file(MAKE_DIRECTORY ${stage_root})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/src/${stage} ${stage_root}/${stage} SYMBOLIC)
  target_include_directories(pvsim_${stage} PUBLIC $<BUILD_INTERFACE:${stage_root}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/pvsim>)
  target_link_libraries(pvsim_${stage} PUBLIC ${ARG_DEPS})
  pvsim_warnings(pvsim_${stage})
  if(ARG_NOT_INSTALLED OR PVSIM_SANITIZE)
    return()
  endif()
  set_target_properties(pvsim_${stage} PROPERTIES EXPORT_NAME ${stage})
  install(TARGETS pvsim_${stage} EXPORT pvsimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  file(GLOB headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${stage}/*.h)
  foreach(header ${ARG_INTERNAL_HEADERS})
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/src/${stage}/${header})
      message(FATAL_ERROR "pvsim_stage(${stage}): no internal header src/${stage}/${header}")
    endif()
    list(REMOVE_ITEM headers ${PROJECT_SOURCE_DIR}/src/${stage}/${header})
    set_property(GLOBAL APPEND PROPERTY PVSIM_INTERNAL_HEADERS ${stage}/${header})
  endforeach()
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pvsim/${stage})
endfunction()
