# Unit, integration and episode tests (ctest) and the one benchmark binary, pvsim_bench.
include(GoogleTest)

# The closed-loop episode tests take most of the test time; the sanitizer job's tree leaves them out.
option(PVSIM_EPISODE_TESTS "Build the closed-loop episode tests (label episode_run)" ON)

# Every test runs with TMPDIR (and gtest's TEST_TMPDIR, which ::testing::TempDir() reads) in a folder
# of the build tree, emptied first by temporary_folder.setup;
# temporary_folder.check, run after them, fails when a test left anything there: the suite leaves the
# system's temporary folder as it found it. pvsim_uses_temporary_folder(TEST...) enrols tests made by
# add_test; pvsim_test enrols the gtest cases it discovers.
set(PVSIM_TEST_TMPDIR ${PROJECT_BINARY_DIR}/test-tmp)
set(PVSIM_TEST_TMPDIR ${PVSIM_TEST_TMPDIR} PARENT_SCOPE)
foreach(mode setup check)
  add_test(NAME temporary_folder.${mode}
    COMMAND ${CMAKE_COMMAND} -DFOLDER=${PVSIM_TEST_TMPDIR} -DMODE=${mode}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/temporary_folder.cmake)
endforeach()
set_tests_properties(temporary_folder.setup PROPERTIES FIXTURES_SETUP temporary_folder)
set_tests_properties(temporary_folder.check PROPERTIES FIXTURES_CLEANUP temporary_folder)
function(pvsim_uses_temporary_folder)
  set_tests_properties(${ARGN} PROPERTIES
    ENVIRONMENT "TMPDIR=${PVSIM_TEST_TMPDIR};TEST_TMPDIR=${PVSIM_TEST_TMPDIR}"
    FIXTURES_REQUIRED temporary_folder)
endfunction()

# Declares tests/<stage>/<name>_test.cc, linked to that stage's library and the shared helpers.
# Extra arguments: LABELS for ctest -L (e.g. episode), TIMEOUT in seconds.
function(pvsim_test stage name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LABELS;DEPS" ${ARGN})
  if(NOT PVSIM_EPISODE_TESTS AND "episode_run" IN_LIST ARG_LABELS)
    return()
  endif()
  set(target ${stage}_${name}_test)
  add_executable(${target} ${PROJECT_SOURCE_DIR}/tests/${stage}/${name}_test.cc)
  target_link_libraries(${target} PRIVATE pvsim_${stage} pvsim_test_support ${ARG_DEPS} GTest::gmock GTest::gtest_main)
  pvsim_warnings(${target})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # One label per test (gtest_discover_tests cannot pass a list): the stage, joined with any extra label
  # ("cli-episode_run"), so that `ctest -L episode_run` and `ctest -L cli` both select it (-L is a regex).
  string(JOIN "-" labels ${stage} ${ARG_LABELS})
  # The environment through the test launcher: gtest_discover_tests passes a property's list apart.
  set_target_properties(${target} PROPERTIES CROSSCOMPILING_EMULATOR
    "${CMAKE_COMMAND};-E;env;TMPDIR=${PVSIM_TEST_TMPDIR};TEST_TMPDIR=${PVSIM_TEST_TMPDIR}")
  gtest_discover_tests(${target}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS "${labels}" TIMEOUT ${ARG_TIMEOUT} FIXTURES_REQUIRED temporary_folder)
endfunction()

# Declares every tests/<stage>/*_test.cc; a stage's CMakeLists.txt may set <name>_DEPS, <name>_LABELS and
# <name>_TIMEOUT first, then call this.
macro(pvsim_stage_tests stage)
  file(GLOB test_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${stage}/*_test.cc)
  foreach(source ${test_sources})
    get_filename_component(file_name ${source} NAME_WE)
    string(REGEX REPLACE "_test$" "" name ${file_name})
    pvsim_test(${stage} ${name} DEPS ${${name}_DEPS} LABELS ${${name}_LABELS} TIMEOUT ${${name}_TIMEOUT})
  endforeach()
endmacro()

add_library(pvsim_test_support INTERFACE)
target_include_directories(pvsim_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pvsim_test_support INTERFACE PVSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PVSIM_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(pvsim_test_support INTERFACE pvsim_core)

# Every tests/<stage>/<name>_test.cc is a test binary; tests/<stage>/CMakeLists.txt, when present, may add
# DEPS, LABELS or a TIMEOUT by setting <name>_DEPS, <name>_LABELS, <name>_TIMEOUT before the glob runs.
foreach(stage core world import render vision control servo spec episode outputs sweeps cli)
  if(TARGET pvsim_${stage})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
      add_subdirectory(${stage})
    else()
      pvsim_stage_tests(${stage})
    endif()
  endif()
endforeach()

# Fuzz targets and the replay of their corpus (docs/reliability.md).
add_subdirectory(fuzz)

# The installed package (docs/library.md): `cmake --install` into build/install_test/prefix, the headers
# checked, and examples/stepping_law built against it with only CMAKE_PREFIX_PATH and run.
if(NOT PVSIM_SANITIZE)
  get_property(internal_headers GLOBAL PROPERTY PVSIM_INTERNAL_HEADERS)
  add_test(NAME install.stepping_law
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_and_run_example.sh ${PROJECT_SOURCE_DIR}
      ${PROJECT_BINARY_DIR} "${internal_headers}")
  set_tests_properties(install.stepping_law PROPERTIES LABELS install TIMEOUT 900)
endif()

# The docs against the repository (tools/check_docs.py): every relative link of README.md and docs/*.md
# leads to a file and a heading that exist, and every repository path written in backticks exists. The
# second test runs the checker on a fixture with one broken link, anchor and path of each kind.
if(NOT PVSIM_SANITIZE)
  set(docs_checker ${PROJECT_SOURCE_DIR}/tools/check_docs.py)
  add_test(NAME docs.links COMMAND /usr/bin/python3 ${docs_checker} ${PROJECT_SOURCE_DIR})
  add_test(NAME docs.checker_finds_broken_links
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/checker_test.sh ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs.links docs.checker_finds_broken_links PROPERTIES LABELS docs TIMEOUT 60)
endif()

# The extended tests (label extended-*, docs/reliability.md): `bash tools/setup.sh --extended` configures
# with PVSIM_EXTENDED_TESTS=ON and installs what they need; `ctest -L extended` runs them alone. Off in
# the README's test command, which stays within about ten minutes on a 2-core machine.
option(PVSIM_EXTENDED_TESTS "Add the extended tests (the sanitizer job, the Slurm cluster, the ViSP client) to ctest" OFF)

# The sanitizer job: an ASan + UBSan tree of pvsim in build/sanitizers, built by the test
# sanitizers.build and tested by sanitizers.tests, one ctest of that tree on every core (its tests share
# one temporary folder, so that tree's tests run in one ctest, never in two beside each other). The build,
# the longest test, is started first (COST).
if(PVSIM_EXTENDED_TESTS AND NOT PVSIM_SANITIZE)
  set(sanitizer_job ${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/run_sanitizer_tests.sh)
  set(sanitizer_tree ${PROJECT_BINARY_DIR}/sanitizers)
  add_test(NAME sanitizers.build
    COMMAND bash ${sanitizer_job} build ${PROJECT_SOURCE_DIR} ${sanitizer_tree})
  set_tests_properties(sanitizers.build PROPERTIES LABELS extended-sanitizers FIXTURES_SETUP sanitizer_tree
    PROCESSORS 2 COST 100000 TIMEOUT 2700)
  add_test(NAME sanitizers.tests
    COMMAND bash ${sanitizer_job} test ${PROJECT_SOURCE_DIR} ${sanitizer_tree})
  set_tests_properties(sanitizers.tests PROPERTIES LABELS extended-sanitizers
    FIXTURES_REQUIRED sanitizer_tree PROCESSORS 2 COST 10000 TIMEOUT 2700)
endif()

# The one-node Slurm cluster (tools/slurm/local_cluster.sh, as root): a sweep as array tasks of
# tools/slurm/pvsim_sweep.sbatch, a failed shard resubmitted, a cancelled job resumed, the merged results
# compared with a local sweep's (docs/sweeps.md).
if(PVSIM_EXTENDED_TESTS AND NOT PVSIM_SANITIZE)
  add_test(NAME slurm.sweep
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_sweep_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(slurm.sweep PROPERTIES LABELS extended-slurm PROCESSORS 2 TIMEOUT 1200)
endif()

# ViSP as a client (examples/visp_client): its luminance feature and servo task drive pvsim's episode
# from the install tree, in camera and dynamic mode (docs/library.md).
if(PVSIM_EXTENDED_TESTS AND NOT PVSIM_SANITIZE)
  add_test(NAME visp.client
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/visp/visp_client_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(visp.client PROPERTIES LABELS extended-visp TIMEOUT 1200)
endif()

# One benchmark binary for the whole project; each stage adds a tests/bench/<stage>_bench.cc.
# Timing an instrumented build means nothing: none there.
# The ViSP peer of the closed-loop iteration (bench/visp_peer_bench.cc, docs/performance.md) is built
# only where ViSP 3.5 is installed (cmake/PvsimVisp.cmake): a test-only, optional dependency.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
set(visp_bench_source ${CMAKE_CURRENT_SOURCE_DIR}/bench/visp_peer_bench.cc)
list(REMOVE_ITEM bench_sources ${visp_bench_source})
if(bench_sources AND NOT PVSIM_SANITIZE)
  add_executable(pvsim_bench ${bench_sources})
  target_link_libraries(pvsim_bench PRIVATE pvsim_sweeps pvsim_test_support benchmark::benchmark_main)
  pvsim_warnings(pvsim_bench)
  include(${PROJECT_SOURCE_DIR}/cmake/PvsimVisp.cmake)
  pvsim_find_visp()
  if(PVSIM_VISP_FOUND)
    target_sources(pvsim_bench PRIVATE ${visp_bench_source})
    target_link_libraries(pvsim_bench PRIVATE pvsim_visp)
  endif()
endif()
