# HIL tests: real kernel CAN (vcan), inside tools/vcan-run. Not in ASan builds
# (ASan cannot run inside User-Mode Linux): the "hil" preset builds them.
if(NOT VP_HIL)
  return()
endif()
# The interfaces a test creates are shared by all tests only where vcan-run uses the host kernel;
# in User-Mode Linux each test boots its own kernel with its own vcan0, so ctest -j runs them side
# by side. VP_VCAN_LOCK is empty then, else RESOURCE_LOCK vcan0 (decided at configure time, as
# vcan-run decides at run time: tools/vcan-run --check).
execute_process(COMMAND ${PROJECT_SOURCE_DIR}/tools/vcan-run --check OUTPUT_VARIABLE _vcan_how
                ERROR_VARIABLE _vcan_how RESULT_VARIABLE _vcan_rc)
if(_vcan_how MATCHES "User-Mode Linux")
  set(VP_VCAN_LOCK "")
  message(STATUS "HIL: vcan by User-Mode Linux, one kernel per test (ctest -j runs them together)")
else()
  set(VP_VCAN_LOCK RESOURCE_LOCK vcan0)
  message(STATUS "HIL: vcan on the host kernel, shared: the HIL tests hold RESOURCE_LOCK vcan0")
endif()
file(GLOB _frag ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_frag})
  include(${f})
endforeach()
