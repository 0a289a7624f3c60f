file(GLOB _frag ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_frag})
  include(${f})
endforeach()
