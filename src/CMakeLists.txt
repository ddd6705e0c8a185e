# The stages, in the only direction data flows: core → world → import → render → vision → control → servo →
# spec → episode → outputs → sweeps → cli. Each stage links (and so may include) only stages before it.
foreach(stage core world import render vision control servo spec episode outputs sweeps cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
