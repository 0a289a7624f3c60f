# HIL tests: real kernel CAN (vcan), inside tools/vcan-run. Not in ASan builds
# (ASan cannot run inside User-Mode Linux): the "hil" preset builds them.
if(NOT VP_HIL)
  return()
endif()
file(GLOB _frag ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_frag})
  include(${f})
endforeach()
