# The private temporary folder of a ctest run (cmake -DFOLDER=... -DMODE=setup|check -P this file):
# `setup` empties it before the tests, `check` fails, listing them, when the tests left files in it.
if(MODE STREQUAL "setup")
  file(REMOVE_RECURSE ${FOLDER})
  file(MAKE_DIRECTORY ${FOLDER})
elseif(MODE STREQUAL "check")
  file(GLOB left RELATIVE ${FOLDER} ${FOLDER}/* ${FOLDER}/.*)
  if(left)
    list(JOIN left ", " names)
    message(FATAL_ERROR "the tests left in the temporary folder ${FOLDER}: ${names}")
  endif()
else()
  message(FATAL_ERROR "MODE must be setup or check, got '${MODE}'")
endif()
