# The stages, in the only direction data flows: core → world → render → vision → control → episode → cli.
foreach(stage core world render vision control episode cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
