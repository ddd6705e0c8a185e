# The `pvsim` Python module (pybind11), built into build/python with the plain-Python helpers beside it:
# PYTHONPATH=build/python /usr/bin/python3 -c 'import pvsim'.
# Debian's interpreter, whose numpy, matplotlib and pytest the module and its tests use; never a pyenv or
# virtualenv python first on PATH.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the pvsim module is built for")
find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(pvsim_python MODULE pvsim_module.cc)
set_target_properties(pvsim_python PROPERTIES OUTPUT_NAME pvsim LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(pvsim_python PRIVATE pvsim_sweeps)
target_compile_definitions(pvsim_python PRIVATE PVSIM_DATA_DIR="${PROJECT_SOURCE_DIR}" PVSIM_VERSION="${PROJECT_VERSION}")
pvsim_warnings(pvsim_python)

# The plain-Python parts sit beside the module, so that one PYTHONPATH entry serves both.
foreach(script pvsim_gym.py)
  add_custom_command(TARGET pvsim_python POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${PROJECT_BINARY_DIR}/python/${script})
endforeach()

if(BUILD_TESTING)
  # pytest's tmp_path folders go to the build tree (pytest keeps the last three), and TMPDIR to the
  # folder the temporary_folder fixture checks (tests/CMakeLists.txt).
  add_test(NAME python_api
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
            --basetemp=${PROJECT_BINARY_DIR}/python/pytest-tmp ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_api PROPERTIES
    ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PVSIM_BINARY=${PROJECT_BINARY_DIR}/pvsim;TMPDIR=${PROJECT_BINARY_DIR}/test-tmp"
    FIXTURES_REQUIRED temporary_folder LABELS python-episode_run TIMEOUT 900)

  # The fuzz target of the module's argument checks (fuzz/argument_fuzzer.py): every input of
  # fuzz/corpus/ replayed as a test of its own, label fuzz, as the C++ targets' corpora are.
  file(GLOB python_corpus CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/*)
  foreach(input ${python_corpus})
    get_filename_component(input_name ${input} NAME)
    add_test(NAME fuzz_python_arguments.${input_name}
      COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/argument_fuzzer.py ${input}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(fuzz_python_arguments.${input_name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;TMPDIR=${PROJECT_BINARY_DIR}/test-tmp"
      FIXTURES_REQUIRED temporary_folder LABELS fuzz TIMEOUT 120)
  endforeach()
endif()
